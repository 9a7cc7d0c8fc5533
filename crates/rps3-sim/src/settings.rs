//! The run settings every front end shares: [`RunSettings`].
//!
//! One flat, typed record of every setting a run takes, by the names the
//! Python keywords, the scenario file (TOML, [`FORMAT`]), the command line's
//! `--set name=value`, sweeps and tuning all use. The names are defined here
//! once, as the serde field names of [`RunSettings`] and [`GainSettings`]
//! (and, for names of values, by [`Named`]); nothing else in the crates
//! matches a setting's name as a string. Each front end deserializes its
//! input into a `RunSettings` once; [`crate::Scenario::from_settings`] turns
//! it into the grouped, typed [`crate::Scenario`] in one fixed order, so the
//! result never depends on the order the settings were written in.
//!
//! A setting left `None` takes the scenario's default. Unknown names are
//! refused with the closest known one ([`check_names`]); settings that do
//! not apply to the law or its plant are refused by `from_settings`.
//!
//! `deny_unknown_fields` is on every struct and nothing is flattened (serde
//! does not refuse unknown fields of flattened structs), so the gains are a
//! nested group, `gains = { kp = … }` or a `[gains]` table.
//!
//! A scenario's settings merged over another's: what the second gives wins, the rest stays:
//!
//! ```
//! use rps3_sim::names::LawKind;
//! use rps3_sim::settings::RunSettings;
//! let base = RunSettings { controller: Some(LawKind::Ccs), dt: Some(0.01), ..RunSettings::NONE };
//! let over = RunSettings { dt: Some(1e-3), ..RunSettings::NONE };
//! let merged = base.merged(&over);
//! assert_eq!((merged.controller, merged.dt), (Some(LawKind::Ccs), Some(1e-3)));
//! ```

use crate::names::{DriveKind, LawKind, ModelKind, NameList};
pub use crate::names::{Named, PlantKind};
use core::fmt;
use core::marker::PhantomData;
use rps3_core::control::{ContourDirection, ForceStopTarget, Precompensation};
use rps3_core::kinematics::JacobianForm;
use rps3_core::scalar::Precision;
use rps3_core::trajectory::ThesisTrajectory;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

/// The scenario file format this version writes and reads.
pub const FORMAT: u32 = 1;

/// Serde by [`Named`] name, for optional fields (`#[serde(with = "by_name")]`).
pub mod by_name {
    use super::*;

    /// Write the name.
    pub fn serialize<T: Named, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_some(v.name()),
            None => s.serialize_none(),
        }
    }

    struct NameVisitor<T>(PhantomData<T>);

    impl<T: Named> Visitor<'_> for NameVisitor<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "a {} name: {}", T::KIND, NameList::<T>(PhantomData))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<T, E> {
            T::from_name(v).ok_or_else(|| {
                E::custom(format_args!(
                    "unknown {} '{v}'{}; known: {}",
                    T::KIND,
                    Suggestion(closest(v, T::ALL.iter().map(|t| t.name()))),
                    NameList::<T>(PhantomData)
                ))
            })
        }
    }

    struct SomeVisitor<T>(PhantomData<T>);

    impl<'de, T: Named> Visitor<'de> for SomeVisitor<T> {
        type Value = Option<T>;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "a {} name: {}", T::KIND, NameList::<T>(PhantomData))
        }
        fn visit_none<E: de::Error>(self) -> Result<Option<T>, E> {
            Ok(None)
        }
        fn visit_unit<E: de::Error>(self) -> Result<Option<T>, E> {
            Ok(None)
        }
        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
            d.deserialize_str(NameVisitor(PhantomData)).map(Some)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Option<T>, E> {
            NameVisitor(PhantomData).visit_str(v).map(Some)
        }
    }

    /// Read a name.
    pub fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<Option<T>, D::Error> {
        d.deserialize_option(SomeVisitor(PhantomData))
    }
}

/// " (did you mean 'x'?)" or nothing.
struct Suggestion(Option<&'static str>);

impl fmt::Display for Suggestion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(n) => write!(f, " (did you mean '{n}'?)"),
            None => Ok(()),
        }
    }
}

/// One number for all three, or one per leg or pose coordinate (z, α, β):
/// `2.0` or `[1.0, 2.0, 1.0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PerAxis {
    /// The same for all three.
    All(f64),
    /// One each.
    Each([f64; 3]),
}

impl PerAxis {
    /// The three values.
    pub const fn values(self) -> [f64; 3] {
        match self {
            PerAxis::All(x) => [x, x, x],
            PerAxis::Each(v) => v,
        }
    }

    /// The one value, if it is one.
    pub const fn scalar(self) -> Option<f64> {
        match self {
            PerAxis::All(x) => Some(x),
            PerAxis::Each(_) => None,
        }
    }
}

impl From<f64> for PerAxis {
    fn from(x: f64) -> Self {
        PerAxis::All(x)
    }
}

impl From<[f64; 3]> for PerAxis {
    fn from(v: [f64; 3]) -> Self {
        PerAxis::Each(v)
    }
}

impl Serialize for PerAxis {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerAxis::All(x) => s.serialize_f64(*x),
            PerAxis::Each(v) => {
                let mut seq = s.serialize_seq(Some(3))?;
                for x in v {
                    seq.serialize_element(x)?;
                }
                seq.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PerAxis;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(x as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
                let mut v = [0.0; 3];
                let mut n = 0;
                while let Some(x) = seq.next_element::<f64>()? {
                    if n == 3 {
                        return Err(de::Error::invalid_length(4, &self));
                    }
                    if let Some(slot) = v.get_mut(n) {
                        *slot = x;
                    }
                    n += 1;
                }
                match n {
                    1 => Ok(PerAxis::All(v[0])),
                    3 => Ok(PerAxis::Each(v)),
                    _ => Err(de::Error::invalid_length(n, &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// The gains of a run by name, each `None` where the preset's stands.
/// Position laws take `kp`, `ki`, `kd`, `ff1`, `contour_kp`, `contour_ki`,
/// `precomp_kp`, `precomp_ki` (m per m, in the drive's unit per m as the
/// thesis printed them ×1000); computed-torque laws `kp`, `kv`,
/// `contour_kp`, `contour_ki`, `precomp_kp`, `precomp_ki` (s⁻², s⁻¹, …);
/// hybrid laws `md`, `kp`, `kv`, `contour_kp`, `contour_ki` (one number or
/// three for z, α, β) and `kw`, `ki`.
#[serde_with::skip_serializing_none]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainSettings {
    /// Proportional gain.
    pub kp: Option<PerAxis>,
    /// Integral gain.
    pub ki: Option<PerAxis>,
    /// Derivative gain (position laws).
    pub kd: Option<PerAxis>,
    /// Velocity feed-forward (position laws).
    pub ff1: Option<PerAxis>,
    /// Velocity gain (force and hybrid laws).
    pub kv: Option<PerAxis>,
    /// Force-loop gain (hybrid laws).
    pub kw: Option<PerAxis>,
    /// Desired inertia (hybrid laws), per z, α, β.
    pub md: Option<PerAxis>,
    /// Cross-coupled contour P gain.
    pub contour_kp: Option<PerAxis>,
    /// Cross-coupled contour I gain.
    pub contour_ki: Option<PerAxis>,
    /// CCPM precompensation P gain.
    pub precomp_kp: Option<PerAxis>,
    /// CCPM precompensation I gain.
    pub precomp_ki: Option<PerAxis>,
}

impl GainSettings {
    /// No gain given.
    pub const NONE: GainSettings = GainSettings {
        kp: None,
        ki: None,
        kd: None,
        ff1: None,
        kv: None,
        kw: None,
        md: None,
        contour_kp: None,
        contour_ki: None,
        precomp_kp: None,
        precomp_ki: None,
    };
}

/// Every setting of a run, by its one name; `None`: the default.
///
/// Units are SI. Periods are in seconds and must be whole multiples of `dt`;
/// position laws' `max_command` and gains are in the drive's unit (control
/// units of the identified legs, pulses on the rig), force laws' `max_force`
/// in N.
#[serde_with::skip_serializing_none]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Scenario file format (files only; [`FORMAT`]).
    pub format: Option<u32>,
    /// A thesis trajectory by name (files; other front ends give the trajectory itself).
    #[serde(default, with = "by_name")]
    pub trajectory: Option<ThesisTrajectory>,
    /// The controller.
    #[serde(default, with = "by_name")]
    pub controller: Option<LawKind>,
    /// Control period, s (default 0.01, the thesis's).
    pub dt: Option<f64>,
    /// The thesis trajectory whose table's gains the run starts from
    /// (default: the run's own, for a thesis trajectory; a user or G-code
    /// trajectory has none and needs `preset` or `gains`).
    #[serde(default, with = "by_name")]
    pub preset: Option<ThesisTrajectory>,
    /// Gains over the preset's.
    pub gains: Option<GainSettings>,
    /// The controller's kinematic model: 'thesis' or 'exact'.
    #[serde(default, with = "by_name")]
    pub model: Option<ModelKind>,
    /// The model turning the plant's true lengths into the true pose (default: `model`).
    #[serde(default, with = "by_name")]
    pub truth: Option<ModelKind>,
    /// The controller's arithmetic: 'f64' or 'f32' (plant and metrics stay f64).
    #[serde(default, with = "by_name")]
    pub precision: Option<Precision>,
    /// Sensor resolution, m (e.g. 1e-6; 0: an ideal sensor, as unset).
    pub quantization: Option<f64>,
    /// Sensor noise, m.
    pub noise_std: Option<f64>,
    /// Noise seed.
    pub seed: Option<u64>,
    /// Sensor read period, s (a whole multiple of `dt`).
    pub read_period: Option<f64>,
    /// Command delay, whole control periods.
    pub delay: Option<u32>,
    /// Command update period, s (a whole multiple of `dt`).
    pub update_period: Option<f64>,
    /// The controller's forward-kinematics tolerance, m.
    pub fk_tolerance: Option<f64>,
    /// The controller's forward-kinematics iteration cap (servo default 8).
    pub fk_max_iterations: Option<u32>,
    /// Seconds the safe stop runs after a fault.
    pub after_fault: Option<f64>,
    /// Back-calculation anti-windup gain, in [0, 1].
    pub anti_windup: Option<f64>,
    /// The contour error: 'thesis' (3.3)–(3.13), 'reference' or 'geometric'.
    #[serde(default, with = "by_name")]
    pub contour_direction: Option<ContourDirection>,
    /// Position laws' plant: 'arx' (the identified legs (3.26)), 'rig'
    /// (the machine's identified drive chain; commands in pulses) or
    /// 'velocity' (its velocity-mode drives; commands in m/s, gains per m
    /// of leg error in m/s).
    #[serde(default, with = "by_name")]
    pub plant: Option<PlantKind>,
    /// ARX legs: one or three time-scale factors.
    pub leg_slowdown: Option<PerAxis>,
    /// CCPM: 'pose' or 'leg_euler'.
    #[serde(default, with = "by_name")]
    pub precompensation: Option<Precompensation>,
    /// CCPM, FC+CCPM: keep the precompensation normal to the path.
    pub projection: Option<bool>,
    /// CCPM with `precompensation='leg_euler'`: 'exact' or 'thesis' (2.20).
    #[serde(default, with = "by_name")]
    pub jacobian: Option<JacobianForm>,
    /// CCPM: tell it the command delay.
    pub tell_delay: Option<bool>,
    /// CCPM on `plant='rig'`: feed the precompensated target to the card too.
    pub feed_precompensation: Option<bool>,
    /// Force laws: feed the reference leg rate and acceleration forward.
    pub feedforward: Option<bool>,
    /// Position laws' command limit, in the drive's unit.
    pub max_command: Option<f64>,
    /// Force and hybrid laws' leg force limit, N.
    pub max_force: Option<f64>,
    /// Rigid plant: 'ideal' or 'motor'.
    #[serde(default, with = "by_name")]
    pub drive: Option<DriveKind>,
    /// Rigid plant: payload, kg.
    pub payload_mass: Option<f64>,
    /// Rigid plant: payload inertia, kg·m².
    pub payload_inertia: Option<f64>,
    /// Rigid plant: viscous leg friction, N·s/m.
    pub leg_friction: Option<f64>,
    /// Rigid plant: largest integrator step, s.
    pub max_step: Option<f64>,
    /// Safe stop of force and hybrid laws: ramp / withdraw time, s.
    pub stop_ramp: Option<f64>,
    /// Safe stop of force laws: 'gravity' or 'zero'.
    #[serde(default, with = "by_name")]
    pub stop_target: Option<ForceStopTarget>,
    /// Safe stop of hybrid laws: withdraw distance, m.
    pub withdraw: Option<f64>,
    /// Hybrid: surface stiffness, N/m.
    pub contact_stiffness: Option<f64>,
    /// Hybrid: desired force, N.
    pub contact_force: Option<f64>,
    /// Hybrid: ramp time of the desired force, s.
    pub force_ramp: Option<f64>,
    /// Hybrid: surface above the start z, m.
    pub contact_offset: Option<f64>,
    /// The true contour metric each cycle: the true pose (forward kinematics
    /// of the plant's lengths) and its distance from the path (default
    /// true). False: neither is computed, and the path IAE and arrays are absent.
    pub path_metrics: Option<bool>,
}

/// `$over`'s value of each listed field where it has one, else `$base`'s,
/// and the `$special` fields as given. The pattern has no `..`: a field left
/// out of the lists does not compile, so a new setting cannot be dropped.
macro_rules! or_each {
    ($ty:ident, $base:expr, $over:expr; $($f:ident),*; $($special:ident: $value:expr),*) => {{
        let $ty { $($f,)* $($special: _,)* } = *$over;
        $ty { $($f: $f.or($base.$f),)* $($special: $value,)* }
    }};
}

impl RunSettings {
    /// Nothing set (every default), as a constant for struct-update syntax.
    pub const NONE: RunSettings = RunSettings {
        format: None,
        trajectory: None,
        controller: None,
        dt: None,
        preset: None,
        gains: None,
        model: None,
        truth: None,
        precision: None,
        quantization: None,
        noise_std: None,
        seed: None,
        read_period: None,
        delay: None,
        update_period: None,
        fk_tolerance: None,
        fk_max_iterations: None,
        after_fault: None,
        anti_windup: None,
        contour_direction: None,
        plant: None,
        leg_slowdown: None,
        precompensation: None,
        projection: None,
        jacobian: None,
        tell_delay: None,
        feed_precompensation: None,
        feedforward: None,
        max_command: None,
        max_force: None,
        drive: None,
        payload_mass: None,
        payload_inertia: None,
        leg_friction: None,
        max_step: None,
        stop_ramp: None,
        stop_target: None,
        withdraw: None,
        contact_stiffness: None,
        contact_force: None,
        force_ramp: None,
        contact_offset: None,
        path_metrics: None,
    };

    /// `self` with every setting `over` gives replaced (gains merged name by name).
    pub fn merged(&self, over: &RunSettings) -> RunSettings {
        let gains = match (self.gains, over.gains) {
            (Some(a), Some(b)) => Some(a.merged(&b)),
            (a, b) => b.or(a),
        };
        or_each!(
            RunSettings,
            self,
            over;
            format,
            trajectory,
            controller,
            dt,
            preset,
            model,
            truth,
            precision,
            quantization,
            noise_std,
            seed,
            read_period,
            delay,
            update_period,
            fk_tolerance,
            fk_max_iterations,
            after_fault,
            anti_windup,
            contour_direction,
            plant,
            leg_slowdown,
            precompensation,
            projection,
            jacobian,
            tell_delay,
            feed_precompensation,
            feedforward,
            max_command,
            max_force,
            drive,
            payload_mass,
            payload_inertia,
            leg_friction,
            max_step,
            stop_ramp,
            stop_target,
            withdraw,
            contact_stiffness,
            contact_force,
            force_ramp,
            contact_offset,
            path_metrics;
            gains: gains
        )
    }
}

impl GainSettings {
    /// `self` with every gain `over` gives replaced.
    pub fn merged(&self, over: &GainSettings) -> GainSettings {
        or_each!(
            GainSettings,
            self,
            over;
            kp, ki, kd, ff1, kv, kw, md, contour_kp, contour_ki, precomp_kp, precomp_ki;
        )
    }
}

/// The field names of a struct `T` deserializes from, as serde's derive
/// lists them (the one definition of the names).
pub fn field_names<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Fields(&'static [&'static str]);
    #[derive(Debug)]
    struct Captured;
    impl fmt::Display for Captured {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("field names captured")
        }
    }
    impl de::StdError for Captured {}
    impl de::Error for Captured {
        fn custom<M: fmt::Display>(_: M) -> Self {
            Captured
        }
    }
    struct Probe<'a>(&'a mut Fields);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = Captured;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Captured> {
            Err(Captured)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Captured> {
            self.0 .0 = fields;
            Err(Captured)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }
    let mut f = Fields(&[]);
    let _ = T::deserialize(Probe(&mut f));
    f.0
}

/// Every setting's name, as [`RunSettings`] defines it.
pub fn setting_names() -> &'static [&'static str] {
    field_names::<RunSettings>()
}

/// Every gain's name, as [`GainSettings`] defines it.
pub fn gain_names() -> &'static [&'static str] {
    field_names::<GainSettings>()
}

/// Which names [`check_names`] checks against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameKind {
    /// [`setting_names`].
    Setting,
    /// [`gain_names`].
    Gain,
}

impl NameKind {
    /// The known names of this kind.
    pub fn known(self) -> &'static [&'static str] {
        match self {
            NameKind::Setting => setting_names(),
            NameKind::Gain => gain_names(),
        }
    }

    /// "setting" or "gain", for messages.
    pub const fn label(self) -> &'static str {
        match self {
            NameKind::Setting => "setting",
            NameKind::Gain => "gain",
        }
    }
}

/// A name that is not a setting (or a gain), with the closest one that is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownSetting<'a> {
    /// What it should have named.
    pub kind: NameKind,
    /// The name given.
    pub name: &'a str,
    /// The known name nearest to it, if any is near.
    pub closest: Option<&'static str>,
}

impl fmt::Display for UnknownSetting<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} '{}'{}",
            self.kind.label(),
            self.name,
            Suggestion(self.closest)
        )
    }
}

#[cfg(feature = "std")]
impl std::error::Error for UnknownSetting<'_> {}

/// Refuse the first of `names` that is not one of `kind`'s known names or
/// of `extra` (a front end's own keywords).
pub fn check_names<'a>(
    kind: NameKind,
    names: impl IntoIterator<Item = &'a str>,
    extra: &[&'static str],
) -> Result<(), UnknownSetting<'a>> {
    let known = kind.known();
    for name in names {
        if !known.contains(&name) && !extra.contains(&name) {
            return Err(UnknownSetting {
                kind,
                name,
                closest: closest(name, known.iter().chain(extra).copied()),
            });
        }
    }
    Ok(())
}

/// The candidate nearest to `name` by edit distance, if within a third of
/// its length (at least 2 edits).
pub fn closest(name: &str, candidates: impl Iterator<Item = &'static str>) -> Option<&'static str> {
    let limit = (name.chars().count() / 3).max(2);
    candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Levenshtein distance over bytes, names being ASCII (longer names cap at 64).
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() > 64 || b.len() > 64 {
        return usize::MAX;
    }
    let mut row = [0usize; 65];
    for (j, r) in row.iter_mut().enumerate().take(b.len() + 1) {
        *r = j;
    }
    for (i, ca) in a.iter().enumerate() {
        let mut diag = i;
        if let Some(r0) = row.first_mut() {
            *r0 = i + 1;
        }
        for (j, cb) in b.iter().enumerate() {
            let up = row.get(j + 1).copied().unwrap_or(usize::MAX);
            let left = row.get(j).copied().unwrap_or(usize::MAX);
            let best = (diag + usize::from(ca != cb)).min(up + 1).min(left + 1);
            diag = up;
            if let Some(r) = row.get_mut(j + 1) {
                *r = best;
            }
        }
    }
    row.get(b.len()).copied().unwrap_or(usize::MAX)
}

/// Scenario files: TOML with the [`RunSettings`] names and `format = 1`.
#[cfg(feature = "std")]
pub mod file {
    use super::*;
    use std::string::{String, ToString};

    /// Why a scenario file (or a `--set`) was refused.
    #[derive(Clone, Debug, PartialEq)]
    pub struct SettingsError(pub String);

    impl fmt::Display for SettingsError {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(&self.0)
        }
    }

    impl std::error::Error for SettingsError {}

    /// Settings from a TOML table: names checked first (with the closest
    /// known one), then the values.
    pub fn from_table(table: toml::Table) -> Result<RunSettings, SettingsError> {
        check_names(NameKind::Setting, table.keys().map(|k| k.as_str()), &[])
            .map_err(|e| SettingsError(e.to_string()))?;
        if let Some(toml::Value::Table(g)) = table.get("gains") {
            check_names(NameKind::Gain, g.keys().map(|k| k.as_str()), &[])
                .map_err(|e| SettingsError(e.to_string()))?;
        }
        let settings: RunSettings = deserialize(toml::Value::Table(table))?;
        Ok(settings)
    }

    /// Deserialize settings (or gains) from any front end's deserializer;
    /// a value error names the setting (`gains.kp: invalid type …`).
    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<T, SettingsError>
    where
        D::Error: fmt::Display,
    {
        serde_path_to_error::deserialize(d).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            let inner = inner.trim_end();
            SettingsError(if path == "." || path.is_empty() {
                inner.to_string()
            } else {
                std::format!("{path}: {inner}")
            })
        })
    }

    /// Parse a scenario file's text. Errors: no `format`, a newer format,
    /// unknown names (with the closest known), values of the wrong kind.
    pub fn from_toml(text: &str) -> Result<RunSettings, SettingsError> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SettingsError(e.to_string()))?;
        let s = from_table(table)?;
        match s.format {
            Some(FORMAT) => Ok(s),
            Some(v) => Err(SettingsError(std::format!(
                "scenario file format {v}: this version reads format {FORMAT}"
            ))),
            None => Err(SettingsError(std::format!(
                "a scenario file starts with `format = {FORMAT}`"
            ))),
        }
    }

    /// The settings as a scenario file (`format` set).
    pub fn to_toml(s: &RunSettings) -> Result<String, SettingsError> {
        let s = RunSettings {
            format: Some(FORMAT),
            ..*s
        };
        toml::to_string(&s).map_err(|e| SettingsError(e.to_string()))
    }

    /// `name=value` (the command line's `--set`) as settings: the value is
    /// TOML (`1e-6`, `true`, `[1, 2, 1]`), or else a bare name (`ccpm`);
    /// `gains.kp=…` sets a gain.
    pub fn from_assignments<'a>(
        assignments: impl IntoIterator<Item = &'a str>,
    ) -> Result<RunSettings, SettingsError> {
        let mut table = toml::Table::new();
        for a in assignments {
            let Some((name, value)) = a.split_once('=') else {
                return Err(SettingsError(std::format!(
                    "--set {a}: expected name=value"
                )));
            };
            let (name, value) = (name.trim(), value.trim());
            let value = std::format!("v = {value}")
                .parse::<toml::Table>()
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(value.to_string()));
            match name.split_once('.') {
                Some(("gains", gain)) => {
                    let gains = table
                        .entry("gains")
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                    if let toml::Value::Table(g) = gains {
                        g.insert(gain.to_string(), value);
                    }
                }
                _ => {
                    table.insert(name.to_string(), value);
                }
            }
        }
        from_table(table)
    }
}
