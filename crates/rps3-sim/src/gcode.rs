//! G-code in: programs in `Z A B F` read block by block into moves, without a
//! heap (the syntax by the `gcode` crate's visitor parser, the modal state
//! here, with LinuxCNC's meaning of each word).
//!
//! Supported: `G0`, `G1`, `G4 P` (dwell, s), `G20`/`G21` (inch/mm),
//! `G90`/`G91` (absolute/incremental), `G93`/`G94` (inverse time / units per
//! minute), `G61` (exact stop) and `G64 [P tol] [Q tol]` (blend within `P`, a
//! length; merge collinear feed moves within `Q`, below), `F`, `N`, comments
//! `( )` and `;`, `M2`/`M30` (end; later lines are ignored), `%`. Axis words:
//! `Z` in length units, `A` and `B` in degrees — the pose's α and β. Every
//! other word or code is refused, naming it and its column: `X`/`Y`/`C` (this
//! machine has no such axis), arcs `G2`/`G3`, spindle and coolant `M` codes,
//! parameters `#…`, expressions; and, as LinuxCNC refuses them, a `P` or `Q`
//! that no code of its line uses, and an inverse-time `G1` without its own F.
//!
//! `G64 Q` is LinuxCNC's naive-CAM tolerance (its `emccanon` segment
//! chaining): in blend mode, consecutive `G1` moves at the same feed rate
//! that move Z alone are merged into one straight move while every chained
//! end point lies within `Q` of the merged move, at most 100 links; a move of
//! A or B, a change of feed rate, mode or motion, a dwell or the end of the
//! program ends the chain. Without Q, G64 P's tolerance is used for both (as
//! LinuxCNC); with neither, and under `G61`, nothing is merged.
//!
//! Feed as LinuxCNC: under `G94` a move in which Z changes goes at F length
//! units per minute along z, with A/B coordinated (they arrive together); a
//! pure A/B move takes F in degrees per minute along `√(ΔA² + ΔB²)`. Under
//! `G93` a `G1` takes `1/F` minutes and needs F on its own line. `G0` is a
//! rapid: as fast as the limits allow (the planner decides).
//!
//! Numbers are read from the source text as `f64` (not the crate's `f32`),
//! so a program written with 9 digits comes back to 9 digits.
//!
//! The interpreter hands each move to a callback; the planner
//! (`trajectory::planned`, `std`) turns moves into a trajectory.
//!
//! A program's moves in SI units, one at a time (10 mm at 60 mm/min takes 10 s):
//!
//! ```
//! use rps3_core::kinematics::Pose;
//! use rps3_sim::gcode::{interpret, MoveKind, PathMode, ProgramStart};
//! let start = ProgramStart { pose: Pose::new(0.27, 0.0, 0.0), path: PathMode::ExactStop };
//! let mut moves = Vec::new();
//! let n = interpret("G21 G94\nG1 Z280 F60\nG4 P0.5\n", &start, |m| Ok(moves.push(*m)))?;
//! assert_eq!(n, moves.len());
//! assert!((moves[0].end.z() - 0.280).abs() < 1e-12);
//! assert!(matches!(moves[0].kind, MoveKind::Feed { duration } if (duration - 10.0).abs() < 1e-9));
//! assert!(matches!(moves[1].kind, MoveKind::Dwell { seconds } if seconds == 0.5));
//! # Ok::<(), rps3_sim::gcode::GcodeError>(())
//! ```

use core::fmt;
use gcode::core::{
    BlockVisitor, CommandVisitor, ControlFlow, Diagnostics, HasDiagnostics, Number, ProgramVisitor,
    Span, TokenType, Value,
};
use rps3_core::kinematics::Pose;

/// What went wrong in a program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GcodeErrorKind {
    /// The syntax: what the parser found and (first of) what it expected.
    Syntax {
        /// What was expected there.
        expected: &'static str,
    },
    /// A word this machine does not have (X, Y, C, …).
    UnsupportedWord {
        /// The letter.
        letter: char,
    },
    /// A G or M code not supported (G2/G3 arcs, M3 spindle, …).
    UnsupportedCode {
        /// `'G'` or `'M'`.
        letter: char,
        /// Its number times ten (G61.1 → 611).
        number: u32,
    },
    /// A word given twice on one line.
    RepeatedWord {
        /// The letter.
        letter: char,
    },
    /// Two codes of the same modal group on one line (G0 G1, G90 G91, …).
    ModalConflict,
    /// A number that is not a finite decimal (NaN, overflow, `#` parameters).
    BadNumber,
    /// A `G1` without a feed under G94: none set yet.
    MissingFeed,
    /// A `G1` under G93 (inverse time) without F on its own line.
    MissingInverseTimeFeed,
    /// A word no code of its line uses (`P` without G4 or G64, `Q` without G64).
    UnusedWord {
        /// The letter.
        letter: char,
    },
    /// A feed that is zero or negative.
    NonPositiveFeed,
    /// Axis words with no motion mode (G0 or G1) set yet.
    NoMotionMode,
    /// `G4` without `P`, or a negative dwell.
    BadDwell,
    /// `G64 P` or `Q` negative.
    BadTolerance,
    /// Axis words in a `G4` block.
    AxisWordsInDwell,
    /// The program holds no move.
    EmptyProgram,
    /// Too many codes on one line for the fixed buffer.
    TooManyCodes,
    /// A planned move leaves the limits: the core's error (stroke, TOW).
    Limit(rps3_core::Error),
    /// The planner could not meet the motion limits on this move.
    Unplannable,
}

/// A bad program: where (1-based line and column, in characters) and what.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GcodeError {
    /// Line, 1-based.
    pub line: u32,
    /// Column, 1-based, in characters.
    pub column: u32,
    /// What.
    pub kind: GcodeErrorKind,
}

impl fmt::Display for GcodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, column {}: ", self.line, self.column)?;
        match self.kind {
            GcodeErrorKind::Syntax { expected } => write!(f, "syntax error, expected {expected}"),
            GcodeErrorKind::UnsupportedWord { letter } => write!(
                f,
                "unsupported word {letter} (this machine takes Z, A, B, F, P, Q, N; expected one of them)"
            ),
            GcodeErrorKind::UnsupportedCode { letter, number } => {
                write!(f, "unsupported code {letter}{}", number / 10)?;
                if number % 10 != 0 {
                    write!(f, ".{}", number % 10)?;
                }
                f.write_str(" (expected G0, G1, G4, G20, G21, G61, G64, G90, G91, G93, G94, M2 or M30)")
            }
            GcodeErrorKind::RepeatedWord { letter } => {
                write!(f, "word {letter} given twice (expected it once per line)")
            }
            GcodeErrorKind::ModalConflict => {
                f.write_str("two codes of one modal group on a line (expected one)")
            }
            GcodeErrorKind::BadNumber => f.write_str("expected a finite decimal number"),
            GcodeErrorKind::MissingFeed => {
                f.write_str("G1 without a feed (expected F, units per minute under G94)")
            }
            GcodeErrorKind::MissingInverseTimeFeed => f.write_str(
                "inverse-time G1 without F on its line (expected F: under G93 on every G1 line)",
            ),
            GcodeErrorKind::UnusedWord { letter } => {
                let users = if letter == 'P' { "G4 or G64" } else { "G64" };
                write!(f, "{letter} word with no {users} on its line to use it")
            }
            GcodeErrorKind::NonPositiveFeed => f.write_str("expected a positive feed F"),
            GcodeErrorKind::NoMotionMode => {
                f.write_str("axis words with no motion mode (expected G0 or G1 first)")
            }
            GcodeErrorKind::BadDwell => f.write_str("G4 expects P, a dwell time ≥ 0 in seconds"),
            GcodeErrorKind::BadTolerance => f.write_str("G64 expects P ≥ 0 and Q ≥ 0"),
            GcodeErrorKind::AxisWordsInDwell => {
                f.write_str("axis words in a G4 block (expected a dwell alone)")
            }
            GcodeErrorKind::EmptyProgram => f.write_str("empty program (expected at least one move)"),
            GcodeErrorKind::TooManyCodes => f.write_str("too many codes on one line"),
            GcodeErrorKind::Limit(e) => write!(f, "move leaves the limits: {e}"),
            GcodeErrorKind::Unplannable => {
                f.write_str("the planner could not meet the motion limits on this move")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for GcodeError {}

/// Length units of a program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// G21, mm.
    Millimetre,
    /// G20, inch.
    Inch,
}

impl Units {
    /// Metres per unit.
    pub const fn metres(self) -> f64 {
        match self {
            Units::Millimetre => 1e-3,
            Units::Inch => 25.4e-3,
        }
    }
}

/// How a move ends into the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathMode {
    /// G61: stop at the end of every move.
    ExactStop,
    /// G64 P: blend with the next move, deviating at most this far, m
    /// (`f64::INFINITY` for G64 without P: as fast as the blend allows).
    Blend(f64),
}

/// What a move is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MoveKind {
    /// G0: as fast as the limits allow.
    Rapid,
    /// G1: at most the programmed feed; `duration` is the time it takes at
    /// that feed, s.
    Feed {
        /// Nominal duration at the programmed feed, s.
        duration: f64,
    },
    /// G4: stand still this long, s.
    Dwell {
        /// Seconds.
        seconds: f64,
    },
}

/// One move of a program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GcodeMove {
    /// Source line, 1-based.
    pub line: u32,
    /// Column of the block's first word, 1-based.
    pub column: u32,
    /// Rapid, feed or dwell.
    pub kind: MoveKind,
    /// Pose at the start.
    pub start: Pose,
    /// Pose at the end (the start for a dwell).
    pub end: Pose,
    /// How it ends into the next move.
    pub path: PathMode,
}

const LETTERS: usize = 26;
const MAX_CODES: usize = 8;

#[derive(Clone, Copy)]
struct Word {
    value: f64,
    span: Span,
}

/// The words of one block, gathered before it is executed.
#[derive(Clone, Copy)]
struct BlockWords {
    words: [Option<Word>; LETTERS],
    codes: [(char, u32, Span); MAX_CODES],
    n_codes: usize,
    first: Option<Span>,
}

impl BlockWords {
    const fn new() -> Self {
        Self {
            words: [None; LETTERS],
            codes: [('G', 0, Span::new(0, 0, 0)); MAX_CODES],
            n_codes: 0,
            first: None,
        }
    }
}

#[derive(Clone, Copy)]
struct Modal {
    units: Units,
    incremental: bool,
    inverse_time: bool,
    path: PathMode,
    /// G64 Q (or P): the naive-CAM tolerance, m (0: no merging).
    naive_cam: f64,
    motion: Option<u32>,
    feed: Option<f64>,
    pose: Pose,
    ended: bool,
    moves: usize,
}

/// LinuxCNC's naive-CAM chain limit: a chain takes no more links past this.
const MAX_CHAIN: usize = 100;

/// Feed moves of Z alone being merged (G64 Q): the merged move so far, the
/// feed rate it runs at (m of z per minute), the z of every chained end, and
/// where to report it (its last block, as LinuxCNC).
#[derive(Clone, Copy)]
struct Chain {
    merged: GcodeMove,
    rate: f64,
    ends: [f64; MAX_CHAIN + 1],
    n: usize,
    offset: usize,
}

/// Where a byte offset falls: (1-based line, 1-based column in characters).
pub fn line_column(src: &str, offset: usize) -> (u32, u32) {
    let offset = offset.min(src.len());
    let before = src.get(..offset).unwrap_or(src);
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(start..).map_or(0, |s| s.chars().count()) + 1;
    (line as u32, column as u32)
}

struct Interpreter<'s, F> {
    src: &'s str,
    /// Where the last move was located (offset, its line, that line's
    /// start): moves come in order, so each is found from the last one's
    /// place, not from the program's start.
    cursor: (usize, u32, usize),
    modal: Modal,
    block: BlockWords,
    chain: Option<Chain>,
    error: Option<GcodeError>,
    sink: F,
}

impl<F> Interpreter<'_, F> {
    /// Line and column (1-based, in characters) of byte `offset`, as
    /// [`line_column`] gives them, counted on from the last one located.
    fn locate(&mut self, offset: usize) -> (u32, u32) {
        let offset = offset.min(self.src.len());
        if offset < self.cursor.0 || !self.src.is_char_boundary(offset) {
            return line_column(self.src, offset);
        }
        let (from, mut line, mut start) = self.cursor;
        let span = self.src.get(from..offset).unwrap_or("");
        for (i, b) in span.bytes().enumerate() {
            if b == b'\n' {
                line += 1;
                start = from + i + 1;
            }
        }
        self.cursor = (offset, line, start);
        let column = self.src.get(start..offset).map_or(0, |s| s.chars().count()) + 1;
        (line, column as u32)
    }

    fn fail_at(&mut self, offset: usize, kind: GcodeErrorKind) {
        if self.error.is_none() {
            let (line, column) = line_column(self.src, offset);
            self.error = Some(GcodeError { line, column, kind });
        }
    }
}

impl<F> Diagnostics for Interpreter<'_, F> {
    fn emit_unknown_content(&mut self, _text: &str, span: Span) {
        self.fail_at(span.start, GcodeErrorKind::Syntax { expected: "a word" });
    }
    fn emit_unexpected(&mut self, _actual: &str, expected: &[TokenType], span: Span) {
        let expected = match expected.first() {
            Some(TokenType::Number) => "a number",
            Some(TokenType::Letter) => "a word (letter and number)",
            Some(TokenType::Comment) => "a comment",
            Some(TokenType::Newline) => "the end of the line",
            _ => "a word",
        };
        self.fail_at(span.start, GcodeErrorKind::Syntax { expected });
    }
    fn emit_parse_int_error(&mut self, _value: &str, _error: core::num::ParseIntError, span: Span) {
        self.fail_at(span.start, GcodeErrorKind::BadNumber);
    }
}

impl<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>> ProgramVisitor for Interpreter<'_, F> {
    fn start_block(&mut self) -> ControlFlow<impl BlockVisitor + '_> {
        if self.error.is_some() {
            return ControlFlow::Break(());
        }
        self.block = BlockWords::new();
        ControlFlow::Continue(BlockReader { it: self })
    }
}

struct BlockReader<'a, 's, F> {
    it: &'a mut Interpreter<'s, F>,
}

impl<F> HasDiagnostics for BlockReader<'_, '_, F> {
    fn diagnostics(&mut self) -> &mut dyn Diagnostics {
        &mut *self.it
    }
}

/// Parse the number of a word from the source text in `f64`: the span
/// covers the letter, any blanks, and the number (signs, digits, one point —
/// the lexer admits nothing else).
fn word_number(src: &str, span: Span) -> Option<f64> {
    let text = src.get(span.start..span.end())?;
    let digits = text.get(text.chars().next()?.len_utf8()..)?.trim();
    if digits.is_empty()
        || !digits
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+'))
    {
        return None;
    }
    digits.parse::<f64>().ok().filter(|x| x.is_finite())
}

impl<F> BlockReader<'_, '_, F> {
    fn add_word(&mut self, letter: char, value: Value<'_>, span: Span) {
        let letter = letter.to_ascii_uppercase();
        let Some(index) = (letter as usize)
            .checked_sub('A' as usize)
            .filter(|i| *i < LETTERS)
        else {
            self.it
                .fail_at(span.start, GcodeErrorKind::UnsupportedWord { letter });
            return;
        };
        if !matches!(letter, 'Z' | 'A' | 'B' | 'F' | 'P' | 'Q') {
            self.it
                .fail_at(span.start, GcodeErrorKind::UnsupportedWord { letter });
            return;
        }
        let parsed = match value {
            Value::Literal(_) => word_number(self.it.src, span),
            Value::Variable(_) => None,
        };
        let Some(value) = parsed else {
            self.it.fail_at(span.start, GcodeErrorKind::BadNumber);
            return;
        };
        let Some(slot) = self.it.block.words.get_mut(index) else {
            return;
        };
        if slot.is_some() {
            self.it
                .fail_at(span.start, GcodeErrorKind::RepeatedWord { letter });
            return;
        }
        *slot = Some(Word { value, span });
    }

    fn add_code(&mut self, letter: char, number: Number) -> Slot {
        let code = number.major() * 10 + number.minor().map_or(0, |m| m.get());
        let block = &mut self.it.block;
        match block.codes.get_mut(block.n_codes) {
            Some(slot) => {
                *slot = (letter, code, Span::new(0, 0, 0));
                block.n_codes += 1;
                Slot::Code(block.n_codes - 1)
            }
            None => Slot::Refused(GcodeErrorKind::TooManyCodes),
        }
    }
}

/// Where a command's span goes once the parser reports it.
#[derive(Clone, Copy)]
enum Slot {
    Code(usize),
    Refused(GcodeErrorKind),
}

/// The arguments of one code (they are words of the block, as in LinuxCNC).
struct ArgumentReader<'b, 'a, 's, F> {
    block: &'b mut BlockReader<'a, 's, F>,
    slot: Slot,
}

impl<F> HasDiagnostics for ArgumentReader<'_, '_, '_, F> {
    fn diagnostics(&mut self) -> &mut dyn Diagnostics {
        &mut *self.block.it
    }
}

impl<F> CommandVisitor for ArgumentReader<'_, '_, '_, F> {
    fn argument(&mut self, letter: char, value: Value<'_>, span: Span) {
        self.block.add_word(letter, value, span);
    }

    fn end_command(self, span: Span) {
        match self.slot {
            Slot::Code(i) => {
                if let Some(c) = self.block.it.block.codes.get_mut(i) {
                    c.2 = span;
                }
            }
            Slot::Refused(kind) => self.block.it.fail_at(span.start, kind),
        }
    }
}

impl<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>> BlockVisitor for BlockReader<'_, '_, F> {
    fn word_address(&mut self, letter: char, value: Value<'_>, span: Span) {
        self.add_word(letter, value, span);
    }

    fn start_general_code(&mut self, number: Number) -> ControlFlow<impl CommandVisitor + '_> {
        let slot = self.add_code('G', number);
        ControlFlow::Continue(ArgumentReader { block: self, slot })
    }

    fn start_miscellaneous_code(
        &mut self,
        number: Number,
    ) -> ControlFlow<impl CommandVisitor + '_> {
        let slot = self.add_code('M', number);
        ControlFlow::Continue(ArgumentReader { block: self, slot })
    }

    fn start_tool_change_code(&mut self, _number: Number) -> ControlFlow<impl CommandVisitor + '_> {
        ControlFlow::Continue(ArgumentReader {
            block: self,
            slot: Slot::Refused(GcodeErrorKind::UnsupportedWord { letter: 'T' }),
        })
    }

    fn end_line(self, span: Span) {
        self.it.block.first = Some(span);
        // The parser drops a code whose number it cannot read (G1.23,
        // G99999999999) after a diagnostic this crate cannot name: count the
        // codes in the text instead.
        let text = self.it.src.get(span.start..span.end()).unwrap_or("");
        if count_codes(text) != self.it.block.n_codes {
            self.it.fail_at(span.start, GcodeErrorKind::BadNumber);
        }
        if self.it.error.is_none() && !self.it.modal.ended {
            if let Err((offset, kind)) = execute(self.it) {
                self.it.fail_at(offset, kind);
            }
        }
    }
}

/// G and M letters outside comments.
fn count_codes(text: &str) -> usize {
    let mut depth = 0usize;
    let mut n = 0;
    for c in text.chars() {
        match c {
            ';' if depth == 0 => break,
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            'G' | 'g' | 'M' | 'm' if depth == 0 => n += 1,
            _ => {}
        }
    }
    n
}

/// Execute one gathered block in LinuxCNC's order: feed mode, feed, dwell,
/// units, path mode, distance mode, motion, stop.
fn execute<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>>(
    it: &mut Interpreter<'_, F>,
) -> Result<(), (usize, GcodeErrorKind)> {
    let b = it.block;
    let first = b.first.map_or(0, |s| s.start);
    let word = |letter: char| b.words[(letter as usize) - ('A' as usize)];
    let mut motion: Option<(u32, Span)> = None;
    let mut dwell: Option<Span> = None;
    let mut units: Option<Units> = None;
    let mut distance: Option<bool> = None;
    let mut feed_mode: Option<bool> = None;
    let mut path: Option<bool> = None;
    let mut stop = false;
    for &(letter, code, span) in b.codes.iter().take(b.n_codes) {
        let conflict = |set: bool| {
            if set {
                Err((span.start, GcodeErrorKind::ModalConflict))
            } else {
                Ok(())
            }
        };
        match (letter, code) {
            ('G', 0) | ('G', 10) => {
                conflict(motion.is_some() || dwell.is_some())?;
                motion = Some((code / 10, span));
            }
            ('G', 40) => {
                conflict(motion.is_some() || dwell.is_some())?;
                dwell = Some(span);
            }
            ('G', 200) | ('G', 210) => {
                conflict(units.is_some())?;
                units = Some(if code == 200 {
                    Units::Inch
                } else {
                    Units::Millimetre
                });
            }
            ('G', 900) | ('G', 910) => {
                conflict(distance.is_some())?;
                distance = Some(code == 910);
            }
            ('G', 930) | ('G', 940) => {
                conflict(feed_mode.is_some())?;
                feed_mode = Some(code == 930);
            }
            ('G', 610) | ('G', 640) => {
                conflict(path.is_some())?;
                path = Some(code == 640);
            }
            ('M', 20) | ('M', 300) => stop = true,
            _ => {
                return Err((
                    span.start,
                    GcodeErrorKind::UnsupportedCode {
                        letter,
                        number: code,
                    },
                ))
            }
        }
    }
    // A P or Q no code of the line uses (LinuxCNC's check_other_codes).
    for (letter, users) in [
        ('P', dwell.is_some() || path == Some(true)),
        ('Q', path == Some(true)),
    ] {
        if let (Some(w), false) = (word(letter), users) {
            return Err((w.span.start, GcodeErrorKind::UnusedWord { letter }));
        }
    }
    // Anything but a feed move ends a naive-CAM chain (a mode change, a
    // dwell, a rapid); a feed move decides in `feed_move`.
    if feed_mode.is_some()
        || dwell.is_some()
        || units.is_some()
        || path.is_some()
        || stop
        || motion.is_some_and(|(g, _)| g == 0)
    {
        flush(it)?;
    }
    let m = &mut it.modal;
    if let Some(inverse) = feed_mode {
        m.inverse_time = inverse;
        if inverse {
            m.feed = None; // G93 needs F on every G1 line
        }
    }
    if let Some(f) = word('F') {
        if f.value.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err((f.span.start, GcodeErrorKind::NonPositiveFeed));
        }
        m.feed = Some(f.value);
    }
    let axes = [word('Z'), word('A'), word('B')];
    let has_axes = axes.iter().any(Option::is_some);
    if let Some(span) = dwell {
        if let Some(w) = axes.iter().flatten().next() {
            return Err((w.span.start, GcodeErrorKind::AxisWordsInDwell));
        }
        let Some(p) = word('P').filter(|p| p.value >= 0.0) else {
            return Err((span.start, GcodeErrorKind::BadDwell));
        };
        let mv = GcodeMove {
            line: 0,
            column: 0,
            kind: MoveKind::Dwell { seconds: p.value },
            start: m.pose,
            end: m.pose,
            path: PathMode::ExactStop,
        };
        emit(it, mv, span.start)?;
    }
    let m = &mut it.modal;
    if let Some(u) = units {
        m.units = u;
    }
    if let Some(blend) = path {
        let length = |w: Option<Word>| match w {
            Some(w) if w.value >= 0.0 => Ok(Some(w.value * m.units.metres())),
            Some(w) => Err((w.span.start, GcodeErrorKind::BadTolerance)),
            None => Ok(None),
        };
        if blend {
            let (p, q) = (length(word('P'))?, length(word('Q'))?);
            m.path = PathMode::Blend(p.unwrap_or(f64::INFINITY));
            // Without Q, P serves both (LinuxCNC's convert_control_mode).
            m.naive_cam = q.or(p).unwrap_or(0.0);
        } else {
            m.path = PathMode::ExactStop;
            m.naive_cam = 0.0;
        }
    }
    if let Some(inc) = distance {
        m.incremental = inc;
    }
    if let Some((g, _)) = motion {
        m.motion = Some(g);
    }
    if has_axes {
        let Some(g) = m.motion else {
            let w = axes.iter().flatten().next().map_or(first, |w| w.span.start);
            return Err((w, GcodeErrorKind::NoMotionMode));
        };
        let scale = [
            m.units.metres(),
            core::f64::consts::PI / 180.0,
            core::f64::consts::PI / 180.0,
        ];
        let mut target = m.pose.to_vector();
        for (i, w) in axes.iter().enumerate() {
            if let Some(w) = w {
                let v = w.value * scale[i];
                target[i] = if m.incremental { target[i] + v } else { v };
                if !target[i].is_finite() {
                    return Err((w.span.start, GcodeErrorKind::BadNumber));
                }
            }
        }
        let target = Pose::from_vector(target);
        let mut rate = 0.0;
        let kind = if g == 0 {
            MoveKind::Rapid
        } else {
            let fspan = motion.map_or(first, |(_, s)| s.start);
            // Under G93 every G1 needs F on its own line.
            let f = if m.inverse_time {
                word('F')
                    .map(|w| w.value)
                    .ok_or((fspan, GcodeErrorKind::MissingInverseTimeFeed))?
            } else {
                m.feed.ok_or((fspan, GcodeErrorKind::MissingFeed))?
            };
            let d = target.to_vector() - m.pose.to_vector();
            // The feed rate of z, m per minute, as LinuxCNC sets it (G94: F;
            // G93: the block's length over its time).
            rate = if m.inverse_time {
                libm::fabs(d.x) * f
            } else {
                f * m.units.metres()
            };
            let minutes = if m.inverse_time {
                1.0 / f
            } else if d.x != 0.0 {
                libm::fabs(d.x) / (f * m.units.metres())
            } else {
                let deg = 180.0 / core::f64::consts::PI;
                libm::sqrt(d.y * d.y + d.z * d.z) * deg / f
            };
            if !minutes.is_finite() {
                return Err((fspan, GcodeErrorKind::BadNumber));
            }
            MoveKind::Feed {
                duration: minutes * 60.0,
            }
        };
        let mv = GcodeMove {
            line: 0,
            column: 0,
            kind,
            start: m.pose,
            end: target,
            path: m.path,
        };
        it.modal.pose = target;
        feed_move(it, mv, first, rate)?;
    }
    if stop {
        flush(it)?;
        it.modal.ended = true;
    }
    Ok(())
}

/// Hand a move on, through the naive-CAM chain when it can join one.
fn feed_move<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>>(
    it: &mut Interpreter<'_, F>,
    mv: GcodeMove,
    offset: usize,
    rate: f64,
) -> Result<(), (usize, GcodeErrorKind)> {
    // (Its line and column are set by `emit`, from `offset`.)
    let tol = it.modal.naive_cam;
    let dz = mv.end.z() - mv.start.z();
    let z_alone =
        mv.end.alpha() == mv.start.alpha() && mv.end.beta() == mv.start.beta() && dz != 0.0;
    let joinable = tol > 0.0
        && z_alone
        && rate > 0.0
        && matches!(mv.kind, MoveKind::Feed { .. })
        && matches!(mv.path, PathMode::Blend(_));
    if let Some(c) = it.chain.as_mut() {
        let from = c.merged.start.z();
        let (lo, hi) = if mv.end.z() < from {
            (mv.end.z(), from)
        } else {
            (from, mv.end.z())
        };
        // Each chained end within the tolerance of the merged segment.
        let near = |z: &f64| (lo - *z).max(*z - hi).max(0.0) <= tol;
        let ends = c.ends.get(..c.n).unwrap_or(&[]);
        // The same rate (to rounding: G93's is computed per block).
        let same_rate = libm::fabs(rate - c.rate) <= 1e-12 * c.rate;
        if joinable && same_rate && c.n <= MAX_CHAIN && mv.end.z() != from && ends.iter().all(near)
        {
            if let Some(slot) = c.ends.get_mut(c.n) {
                *slot = mv.end.z();
                c.n += 1;
            }
            c.merged.end = mv.end;
            c.merged.kind = MoveKind::Feed {
                duration: 60.0 * libm::fabs(mv.end.z() - from) / rate,
            };
            c.offset = offset;
            return Ok(());
        }
        flush(it)?;
    }
    if joinable {
        let mut ends = [0.0; MAX_CHAIN + 1];
        ends[0] = mv.end.z();
        it.chain = Some(Chain {
            merged: mv,
            rate,
            ends,
            n: 1,
            offset,
        });
        return Ok(());
    }
    emit(it, mv, offset)
}

/// Hand on the merged move of the chain, if any.
fn flush<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>>(
    it: &mut Interpreter<'_, F>,
) -> Result<(), (usize, GcodeErrorKind)> {
    match it.chain.take() {
        Some(c) => emit(it, c.merged, c.offset),
        None => Ok(()),
    }
}

fn emit<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>>(
    it: &mut Interpreter<'_, F>,
    mut mv: GcodeMove,
    offset: usize,
) -> Result<(), (usize, GcodeErrorKind)> {
    let (line, column) = it.locate(offset);
    mv.line = line;
    mv.column = column;
    it.modal.moves += 1;
    (it.sink)(&mv).map_err(|kind| (offset, kind))
}

/// The modal state a program starts in: mm, absolute, G94, exact stop, no
/// motion mode and no feed (LinuxCNC's defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgramStart {
    /// Where the machine is when the program starts.
    pub pose: Pose,
    /// Initial path mode (LinuxCNC's default: G64 without P).
    pub path: PathMode,
}

/// Read `src` and hand every move to `sink` in order; a `sink` error stops
/// the read and is reported at the move's line. Allocation-free.
///
/// Errors: the first bad word, code or number (with its line and column), a
/// program without moves; nothing after an error reaches `sink`.
///
/// ```
/// use rps3_sim::gcode::{interpret, MoveKind, PathMode, ProgramStart};
/// use rps3_core::kinematics::Pose;
/// let start = ProgramStart { pose: Pose::new(0.27, 0.0, 0.0), path: PathMode::ExactStop };
/// let mut n = 0;
/// interpret("G21 G94 G1 Z280 F60\nA10\n", &start, |m| {
///     if n == 0 {
///         // 10 mm at 60 mm/min: 10 s.
///         assert!(matches!(m.kind, MoveKind::Feed { duration } if (duration - 10.0).abs() < 1e-9));
///     }
///     n += 1;
///     Ok(())
/// })?;
/// assert_eq!(n, 2);
/// # Ok::<(), rps3_sim::gcode::GcodeError>(())
/// ```
pub fn interpret<F: FnMut(&GcodeMove) -> Result<(), GcodeErrorKind>>(
    src: &str,
    start: &ProgramStart,
    sink: F,
) -> Result<usize, GcodeError> {
    let mut it = Interpreter {
        src,
        cursor: (0, 1, 0),
        modal: Modal {
            units: Units::Millimetre,
            incremental: false,
            inverse_time: false,
            path: start.path,
            // LinuxCNC's default naive-CAM tolerance is 0: no merging.
            naive_cam: 0.0,
            motion: None,
            feed: None,
            pose: start.pose,
            ended: false,
            moves: 0,
        },
        block: BlockWords::new(),
        chain: None,
        error: None,
        sink,
    };
    gcode::core::parse(src, &mut it);
    if it.error.is_none() {
        if let Err((offset, kind)) = flush(&mut it) {
            it.fail_at(offset, kind);
        }
    }
    if let Some(e) = it.error {
        return Err(e);
    }
    if it.modal.moves == 0 {
        let (line, column) = line_column(src, src.len());
        return Err(GcodeError {
            line,
            column,
            kind: GcodeErrorKind::EmptyProgram,
        });
    }
    Ok(it.modal.moves)
}
