//! The workload run on the MCU and on the host: each case is one call of the
//! firmware path on trajectory-2 data, prepared once (not counted) and then
//! called repeatedly. Its result values are what the host check compares.
//!
//! The controller cases step a copy of a prepared controller
//! ([`Workload::fresh`]), so every call is the same cycle.

use core::hint::black_box;
use nalgebra::Vector3;
use rps3_core::control::{
    presets, Controller, Measurement, PositionConfig, PositionController, PositionLaw,
};
use rps3_core::kinematics::{
    inverse_kinematics, leg_lengths, ForwardOptions, KinematicModel, LegLengths, Pose, ThesisModel,
};
use rps3_core::trajectory::{ThesisTrajectory, Trajectory, TrajectorySample};
use rps3_core::{Machine, Real};

/// Most result values a case reports.
pub const MAX_VALUES: usize = 4;

/// One case's result values (unused slots are zero).
pub type Values = [f64; MAX_VALUES];

/// The controller the cycle cases run.
pub type Ccpm = PositionController<ThesisModel>;

/// Everything the cases need, built once before counting.
pub struct Workload {
    f64: Kinematics<f64>,
    f32: Kinematics<f32>,
    machine: Machine,
    /// CCPM one cycle after its reset (trajectory 2 at 0.5 s, 10 ms preset):
    /// the next step is the second cycle after a reset, as `examples/cycle_count.rs` counts it.
    ccpm_second: Ccpm,
    second_reference: TrajectorySample,
    second_measurement: Measurement,
    /// CCPM after 100 cycles of a 1 kHz servo (`benches/control.rs`'s
    /// `cycle_steady_1khz` setup).
    ccpm_steady: Ccpm,
    steady_reference: TrajectorySample,
    steady_measurement: Measurement,
    /// The steady controller after a non-finite measurement latched its fault.
    ccpm_faulted: Ccpm,
}

/// The kinematics cases in one scalar: the f64 machine and trajectory
/// data rounded once into `T`.
pub struct Kinematics<T: Real> {
    machine: Machine<T>,
    pose: Pose<T>,
    pose_before: Pose<T>,
    lengths: LegLengths<T>,
}

impl<T: Real> Kinematics<T> {
    fn new(machine: &Machine, pose: &Pose, pose_before: &Pose) -> Self {
        // The lengths are the f64 ones rounded (a sensor reading), not f32 IK.
        Self {
            machine: machine.cast(),
            pose: pose.cast(),
            pose_before: pose_before.cast(),
            lengths: leg_lengths(machine, pose).cast(),
        }
    }

    #[inline(never)]
    fn leg_lengths(&self) -> Values {
        let l = leg_lengths(&self.machine, black_box(&self.pose));
        values3(&l.to_vector().map(T::to_f64), 0.0)
    }

    #[inline(never)]
    fn inverse_kinematics_checked(&self) -> Values {
        match inverse_kinematics(&self.machine, black_box(&self.pose)) {
            Ok(legs) => values3(
                &legs.length.to_vector().map(T::to_f64),
                legs.unit[0][0].to_f64(),
            ),
            Err(_) => [f64::NAN; MAX_VALUES],
        }
    }

    #[inline(never)]
    fn forward_warm(&self) -> Values {
        let options = ForwardOptions::servo();
        let l = black_box(&self.lengths);
        match ThesisModel.forward(&self.machine, l, &self.pose_before, &options) {
            Ok(s) => values3(&s.pose.to_vector().map(T::to_f64), f64::from(s.iterations)),
            Err(_) => [f64::NAN; MAX_VALUES],
        }
    }

    /// Cold start from the home pose with a zero tolerance: every one of
    /// the servo's eight Newton steps runs, then the cap's error.
    #[inline(never)]
    fn forward_at_cap(&self) -> Values {
        let options = ForwardOptions {
            tolerance: T::zero(),
            ..ForwardOptions::servo()
        };
        let guess = self.machine.home_pose();
        match ThesisModel.forward(&self.machine, black_box(&self.lengths), &guess, &options) {
            Err(rps3_core::Error::NotConverged { iterations, .. }) => {
                [f64::from(iterations), 0.0, 0.0, 0.0]
            }
            _ => [f64::NAN; MAX_VALUES],
        }
    }
}

/// The cases, in the order they are reported.
#[derive(Clone, Copy, Debug)]
pub enum Case {
    /// `leg_lengths`: inverse kinematics, lengths only.
    LegLengths,
    /// The same in f32.
    LegLengthsF32,
    /// Checked inverse kinematics in f32.
    InverseKinematicsCheckedF32,
    /// Warm forward kinematics in f32.
    ForwardWarmF32,
    /// Forward kinematics at its cap in f32.
    ForwardAtCapF32,
    /// `inverse_kinematics`: lengths, unit vectors, limit checks.
    InverseKinematicsChecked,
    /// Forward kinematics warm-started from the pose 1 ms earlier (servo options).
    ForwardWarm,
    /// Forward kinematics at its iteration cap (cold start, zero tolerance): the worst case.
    ForwardAtCap,
    /// CCPM: the second cycle after a reset.
    CcpmSecondCycle,
    /// CCPM in the steady state of a 1 kHz servo.
    CcpmSteady1kHz,
    /// CCPM: the cycle whose measurement is non-finite (latches the fault).
    CcpmFaultLatch,
    /// CCPM: the first safe-stop cycle after the latch.
    CcpmFirstSafeStop,
}

impl Case {
    /// Every case.
    pub const ALL: [Case; 12] = [
        Case::LegLengths,
        Case::LegLengthsF32,
        Case::InverseKinematicsCheckedF32,
        Case::ForwardWarmF32,
        Case::ForwardAtCapF32,
        Case::InverseKinematicsChecked,
        Case::ForwardWarm,
        Case::ForwardAtCap,
        Case::CcpmSecondCycle,
        Case::CcpmSteady1kHz,
        Case::CcpmFaultLatch,
        Case::CcpmFirstSafeStop,
    ];

    /// The name reported for this case.
    pub fn name(self) -> &'static str {
        match self {
            Case::LegLengths => "leg_lengths",
            Case::LegLengthsF32 => "f32/leg_lengths",
            Case::InverseKinematicsCheckedF32 => "f32/inverse_kinematics_checked",
            Case::ForwardWarmF32 => "f32/forward_kinematics_warm",
            Case::ForwardAtCapF32 => "f32/forward_kinematics_at_cap",
            Case::InverseKinematicsChecked => "inverse_kinematics_checked",
            Case::ForwardWarm => "forward_kinematics_warm",
            Case::ForwardAtCap => "forward_kinematics_at_cap",
            Case::CcpmSecondCycle => "ccpm_second_cycle",
            Case::CcpmSteady1kHz => "ccpm_steady_1khz",
            Case::CcpmFaultLatch => "ccpm_fault_latch",
            Case::CcpmFirstSafeStop => "ccpm_first_safe_stop",
        }
    }
}

fn ccpm(dt: f64) -> Option<Ccpm> {
    let t = ThesisTrajectory::Trajectory2;
    let mut config = PositionConfig::new(
        PositionLaw::Ccpm,
        presets::position_preset(t, PositionLaw::Ccpm),
    );
    config.dt = dt;
    PositionController::new(ThesisModel, config).ok()
}

fn values3(v: &Vector3<f64>, extra: f64) -> Values {
    [v[0], v[1], v[2], extra]
}

impl Workload {
    /// Build the workload; `None` if any setup step fails (reported as a failed run).
    pub fn new() -> Option<Self> {
        let machine = Machine::thesis();
        let t = ThesisTrajectory::Trajectory2;
        let pose = t.sample(0.5).q;
        let pose_before = t.sample(0.499).q;

        // The second cycle after a reset (examples/cycle_count.rs).
        let mut ccpm_second = ccpm(0.01)?;
        let (r0, r1) = (t.sample(0.5), t.sample(0.51));
        let l0 = leg_lengths(&machine, &r0.q);
        ccpm_second.reset(&machine, &r0.q, &l0);
        ccpm_second.step(&machine, &r0, &Measurement::lengths(l0));
        let second_measurement = Measurement::lengths(leg_lengths(
            &machine,
            &(r1.q - Vector3::new(1e-6, 2e-4, 1e-4)),
        ));

        // The steady state of a 1 kHz servo (benches/control.rs).
        let mut ccpm_steady = ccpm(0.01)?;
        let lag = Vector3::new(1e-6, 2e-5, 1e-5);
        let at = |k: u32| {
            let r = t.sample(0.4 + f64::from(k) * 1e-3);
            let meas = Measurement::lengths(leg_lengths(&machine, &(r.q - lag)));
            (r, meas)
        };
        let (s0, _) = at(0);
        ccpm_steady.reset(&machine, &s0.q, &leg_lengths(&machine, &s0.q));
        for k in 0..100 {
            let (r, meas) = at(k);
            ccpm_steady.step(&machine, &r, &meas);
        }
        let (steady_reference, steady_measurement) = at(100);

        let mut ccpm_faulted = ccpm_steady;
        ccpm_faulted.step(&machine, &steady_reference, &Self::bad_measurement());
        ccpm_faulted.fault()?;

        Some(Self {
            f64: Kinematics::new(&machine, &pose, &pose_before),
            f32: Kinematics::new(&machine, &pose, &pose_before),
            machine,
            ccpm_second,
            second_reference: r1,
            second_measurement,
            ccpm_steady,
            steady_reference,
            steady_measurement,
            ccpm_faulted,
        })
    }

    fn bad_measurement() -> Measurement {
        Measurement::lengths(LegLengths::new(f64::NAN, 0.27, 0.27))
    }

    /// One call of `case`; its result values. Each case is a function of
    /// its own, so that its stack frame is its own.
    ///
    /// `ctrl` is the controller a controller case steps: a copy of
    /// [`Workload::fresh`], made by the caller (so that neither the copy's
    /// instructions nor its stack are the call's).
    pub fn run(&self, case: Case, ctrl: &mut Ccpm) -> Values {
        match case {
            Case::LegLengths => self.f64.leg_lengths(),
            Case::InverseKinematicsChecked => self.f64.inverse_kinematics_checked(),
            Case::ForwardWarm => self.f64.forward_warm(),
            Case::ForwardAtCap => self.f64.forward_at_cap(),
            Case::LegLengthsF32 => self.f32.leg_lengths(),
            Case::InverseKinematicsCheckedF32 => self.f32.inverse_kinematics_checked(),
            Case::ForwardWarmF32 => self.f32.forward_warm(),
            Case::ForwardAtCapF32 => self.f32.forward_at_cap(),
            Case::CcpmSecondCycle => Self::cycle(
                ctrl,
                &self.machine,
                &self.second_reference,
                &self.second_measurement,
            ),
            Case::CcpmSteady1kHz => Self::cycle(
                ctrl,
                &self.machine,
                &self.steady_reference,
                &self.steady_measurement,
            ),
            Case::CcpmFaultLatch => Self::cycle(
                ctrl,
                &self.machine,
                &self.steady_reference,
                &Self::bad_measurement(),
            ),
            Case::CcpmFirstSafeStop => Self::cycle(
                ctrl,
                &self.machine,
                &self.steady_reference,
                &self.steady_measurement,
            ),
        }
    }

    /// One cycle of a copy of `ctrl`.
    #[inline(never)]
    fn cycle(
        ctrl: &mut Ccpm,
        machine: &Machine,
        reference: &TrajectorySample,
        measurement: &Measurement,
    ) -> Values {
        let out = black_box(ctrl).step(machine, reference, measurement);
        values3(&out.command, f64::from(u8::from(out.fault.is_some())))
    }

    /// The prepared controller a controller case steps (any one for the other cases).
    pub fn fresh(&self, case: Case) -> Ccpm {
        match case {
            Case::CcpmSecondCycle => self.ccpm_second,
            Case::CcpmFirstSafeStop => self.ccpm_faulted,
            _ => self.ccpm_steady,
        }
    }
}
