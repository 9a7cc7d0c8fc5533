//! The workload run on the MCU and on the host: each case is one call of the
//! firmware path on trajectory-2 data, in f64 or in f32, prepared once (not
//! counted) and then called repeatedly. Its result values are what the host
//! check compares.
//!
//! Both precisions start from the same f64 data: the machine and every
//! setting are cast once, and the f32 controller's measurements are the f64
//! lengths rounded (a sensor reading), so each controller builds its own
//! state from its own arithmetic. The controller cases step a copy of a
//! prepared controller ([`Workload::fresh`]), so every call is the same cycle.

use core::hint::black_box;
use nalgebra::Vector3;
use rps3_core::control::{Controller, JointFed, Measurement, PositionController, PositionLaw};
use rps3_core::kinematics::{
    inverse_kinematics, leg_lengths, ForwardOptions, KinematicModel, LegLengths, Pose, ThesisModel,
};
use rps3_core::trajectory::{ThesisTrajectory, Trajectory, TrajectorySample};
use rps3_core::{Error, Machine, Real};
use rps3_sim::presets;

/// Most result values a case reports.
pub const MAX_VALUES: usize = 4;

/// One case's result values (unused slots are zero).
pub type Values = [f64; MAX_VALUES];

/// The controller the cycle cases run.
pub type Ccpm<T> = PositionController<ThesisModel, T>;

/// Which arithmetic a case runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// f64 (software on a Cortex-M4F, the FPU on a Cortex-M7).
    F64,
    /// f32 (the FPU on both).
    F32,
}

/// The calls counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    /// `leg_lengths`: inverse kinematics, lengths only.
    LegLengths,
    /// `inverse_kinematics`: lengths, unit vectors, limit checks.
    InverseKinematicsChecked,
    /// Forward kinematics warm-started from the pose 1 ms earlier (servo options).
    ForwardWarm,
    /// Forward kinematics at its iteration cap (cold start, zero tolerance): the worst case.
    ForwardAtCap,
    /// CCPM: the second cycle after a reset (`crates/rps3-sim/examples/cycle_count.rs`).
    CcpmSecondCycle,
    /// CCPM in the steady state of a 1 kHz servo (`cycle_steady_1khz`).
    CcpmSteady1kHz,
    /// CCPM fed joint commands ([`JointFed`]: FK of the commands, their
    /// differences, the cycle) in the steady state of a 1 kHz servo.
    CcpmJointFed1kHz,
    /// CCPM: the cycle whose measurement is non-finite (latches the fault).
    CcpmFaultLatch,
    /// CCPM: the first safe-stop cycle after the latch.
    CcpmFirstSafeStop,
}

impl Call {
    const ALL: [Call; 9] = [
        Call::LegLengths,
        Call::InverseKinematicsChecked,
        Call::ForwardWarm,
        Call::ForwardAtCap,
        Call::CcpmSecondCycle,
        Call::CcpmSteady1kHz,
        Call::CcpmJointFed1kHz,
        Call::CcpmFaultLatch,
        Call::CcpmFirstSafeStop,
    ];

    fn name(self) -> &'static str {
        match self {
            Call::LegLengths => "leg_lengths",
            Call::InverseKinematicsChecked => "inverse_kinematics_checked",
            Call::ForwardWarm => "forward_kinematics_warm",
            Call::ForwardAtCap => "forward_kinematics_at_cap",
            Call::CcpmSecondCycle => "ccpm_second_cycle",
            Call::CcpmSteady1kHz => "ccpm_steady_1khz",
            Call::CcpmJointFed1kHz => "ccpm_joint_fed_1khz",
            Call::CcpmFaultLatch => "ccpm_fault_latch",
            Call::CcpmFirstSafeStop => "ccpm_first_safe_stop",
        }
    }
}

/// One case: a call in a precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Case {
    /// The arithmetic.
    pub precision: Precision,
    /// The call.
    pub call: Call,
}

impl Case {
    /// Every case: the calls in f64, then in f32.
    pub fn all() -> impl Iterator<Item = Case> {
        [Precision::F64, Precision::F32]
            .into_iter()
            .flat_map(|precision| {
                Call::ALL
                    .into_iter()
                    .map(move |call| Case { precision, call })
            })
    }

    /// `f64` or `f32`.
    pub fn precision_name(self) -> &'static str {
        match self.precision {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }

    /// The call's name.
    pub fn call_name(self) -> &'static str {
        self.call.name()
    }
}

/// The joint-fed controller of the joint-fed case.
pub type JointFedCcpm<T> = JointFed<Ccpm<T>, ThesisModel, T>;

/// A copy of a prepared controller, in either precision.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)] // controllers by value, as a servo holds them
pub enum Slot {
    /// An f64 controller.
    F64(Ccpm<f64>),
    /// An f32 controller.
    F32(Ccpm<f32>),
    /// An f64 joint-fed controller.
    JointF64(JointFedCcpm<f64>),
    /// An f32 joint-fed controller.
    JointF32(JointFedCcpm<f32>),
}

/// The data of one precision.
pub struct Scalar<T: Real> {
    machine: Machine<T>,
    pose: Pose<T>,
    pose_before: Pose<T>,
    lengths: LegLengths<T>,
    /// CCPM one cycle after its reset (trajectory 2 at 0.5 s, 10 ms preset).
    ccpm_second: Ccpm<T>,
    second_reference: TrajectorySample<T>,
    second_measurement: Measurement<T>,
    /// CCPM after 100 cycles of a 1 kHz servo (`benches/control.rs`'s setup).
    ccpm_steady: Ccpm<T>,
    steady_reference: TrajectorySample<T>,
    steady_measurement: Measurement<T>,
    /// The steady controller after a non-finite measurement latched its fault.
    ccpm_faulted: Ccpm<T>,
    /// CCPM fed joint commands, after 100 cycles of a 1 kHz servo.
    joint_fed: JointFedCcpm<T>,
    joint_commands: LegLengths<T>,
    joint_measured: LegLengths<T>,
}

fn values3<T: Real>(v: &Vector3<T>, extra: f64) -> Values {
    [v[0].to_f64(), v[1].to_f64(), v[2].to_f64(), extra]
}

/// Trajectory 2's CCPM preset; `dt`: its period, `None` for the preset's.
fn ccpm<T: Real>(dt: Option<f64>) -> Option<Ccpm<T>> {
    let t = ThesisTrajectory::Trajectory2;
    let mut config = presets::position_config(
        PositionLaw::Ccpm,
        presets::position_preset(t, PositionLaw::Ccpm),
    );
    config.dt = dt.unwrap_or(config.dt);
    PositionController::new(ThesisModel, config.cast()).ok()
}

fn bad_measurement<T: Real>() -> Measurement<T> {
    Measurement::lengths(LegLengths::new(T::of(f64::NAN), T::of(0.27), T::of(0.27)))
}

impl<T: Real> Scalar<T> {
    fn new() -> Option<Self> {
        let m64 = Machine::thesis();
        let machine: Machine<T> = m64.cast();
        let t = ThesisTrajectory::Trajectory2;
        let sensor = |q: &Pose| Measurement::lengths(leg_lengths(&m64, q).cast());

        // The second cycle after a reset (crates/rps3-sim/examples/cycle_count.rs).
        let mut ccpm_second = ccpm::<T>(None)?;
        let (r0, r1) = (t.sample(0.5), t.sample(0.51));
        let l0 = sensor(&r0.q);
        ccpm_second.reset(&machine, &r0.q.cast(), &l0.lengths);
        ccpm_second.step(&machine, &r0.cast(), &l0);
        let second_measurement = sensor(&(r1.q - Vector3::new(1e-6, 2e-4, 1e-4)));

        // The steady state of a 1 kHz servo (benches/control.rs).
        let mut ccpm_steady = ccpm::<T>(None)?;
        let lag = Vector3::new(1e-6, 2e-5, 1e-5);
        let at = |k: u32| {
            let r = t.sample(0.4 + f64::from(k) * 1e-3);
            (r.cast::<T>(), sensor(&(r.q - lag)))
        };
        let s0 = t.sample(0.4).q;
        ccpm_steady.reset(&machine, &s0.cast(), &sensor(&s0).lengths);
        for k in 0..100 {
            let (r, meas) = at(k);
            ccpm_steady.step(&machine, &r, &meas);
        }
        let (steady_reference, steady_measurement) = at(100);

        // The same servo fed joint commands (what LinuxCNC's rps3ccpm runs).
        let joint = |k: u32| {
            let r = t.sample(0.4 + f64::from(k) * 1e-3);
            (sensor(&r.q).lengths, sensor(&(r.q - lag)).lengths)
        };
        let forward = ccpm_steady.config.forward;
        let mut joint_fed = JointFed::new(
            machine,
            ThesisModel,
            ccpm::<T>(Some(1e-3))?,
            T::of(1e-3),
            forward,
        );
        let (c0, _) = joint(0);
        joint_fed.reset(&c0, &c0).ok()?;
        for k in 0..100 {
            let (c, m) = joint(k);
            joint_fed.cycle(&c, &m);
        }
        let (joint_commands, joint_measured) = joint(100);

        let mut ccpm_faulted = ccpm_steady;
        ccpm_faulted.step(&machine, &steady_reference, &bad_measurement());
        ccpm_faulted.fault()?;

        let pose = t.sample(0.5).q;
        Some(Self {
            machine,
            pose: pose.cast(),
            pose_before: t.sample(0.499).q.cast(),
            // The lengths are the f64 ones rounded (a sensor reading), not IK in T.
            lengths: leg_lengths(&m64, &pose).cast(),
            ccpm_second,
            second_reference: r1.cast(),
            second_measurement,
            ccpm_steady,
            steady_reference,
            steady_measurement,
            ccpm_faulted,
            joint_fed,
            joint_commands,
            joint_measured,
        })
    }

    fn fresh(&self, call: Call) -> Ccpm<T> {
        match call {
            Call::CcpmSecondCycle => self.ccpm_second,
            Call::CcpmFirstSafeStop => self.ccpm_faulted,
            _ => self.ccpm_steady,
        }
    }

    fn run(&self, call: Call, ctrl: &mut Ccpm<T>) -> Values {
        match call {
            Call::LegLengths => self.leg_lengths(),
            Call::InverseKinematicsChecked => self.inverse_kinematics_checked(),
            Call::ForwardWarm => self.forward_warm(),
            Call::ForwardAtCap => self.forward_at_cap(),
            Call::CcpmSecondCycle => Self::cycle(
                ctrl,
                &self.machine,
                &self.second_reference,
                &self.second_measurement,
            ),
            Call::CcpmSteady1kHz | Call::CcpmFirstSafeStop => Self::cycle(
                ctrl,
                &self.machine,
                &self.steady_reference,
                &self.steady_measurement,
            ),
            Call::CcpmFaultLatch => Self::cycle(
                ctrl,
                &self.machine,
                &self.steady_reference,
                &bad_measurement(),
            ),
            // Run by `run_joint_fed` (its controller is another type).
            Call::CcpmJointFed1kHz => [f64::NAN; MAX_VALUES],
        }
    }

    /// One joint-fed cycle of the copy `ctrl`.
    #[inline(never)]
    fn run_joint_fed(&self, ctrl: &mut JointFedCcpm<T>) -> Values {
        let out = black_box(ctrl).cycle(&self.joint_commands, &self.joint_measured);
        values3(&out.command, f64::from(u8::from(out.fault.is_some())))
    }

    #[inline(never)]
    fn leg_lengths(&self) -> Values {
        let l = leg_lengths(&self.machine, black_box(&self.pose));
        values3(l.as_vector(), 0.0)
    }

    #[inline(never)]
    fn inverse_kinematics_checked(&self) -> Values {
        match inverse_kinematics(&self.machine, black_box(&self.pose)) {
            Ok(legs) => values3(legs.length.as_vector(), legs.unit[0][0].to_f64()),
            Err(_) => [f64::NAN; MAX_VALUES],
        }
    }

    #[inline(never)]
    fn forward_warm(&self) -> Values {
        let options = ForwardOptions::servo();
        let l = black_box(&self.lengths);
        match ThesisModel.forward(&self.machine, l, &self.pose_before, &options) {
            Ok(s) => values3(s.pose.as_vector(), f64::from(s.iterations)),
            Err(_) => [f64::NAN; MAX_VALUES],
        }
    }

    /// Cold start from the home pose with a zero tolerance: every one of the
    /// servo's eight Newton steps runs, then the cap's error.
    #[inline(never)]
    fn forward_at_cap(&self) -> Values {
        let options = ForwardOptions {
            tolerance: T::zero(),
            ..ForwardOptions::servo()
        };
        let guess = self.machine.home_pose();
        match ThesisModel.forward(&self.machine, black_box(&self.lengths), &guess, &options) {
            Err(Error::NotConverged { iterations, .. }) => [f64::from(iterations), 0.0, 0.0, 0.0],
            _ => [f64::NAN; MAX_VALUES],
        }
    }

    /// One cycle of the controller copy `ctrl`.
    #[inline(never)]
    fn cycle(
        ctrl: &mut Ccpm<T>,
        machine: &Machine<T>,
        reference: &TrajectorySample<T>,
        measurement: &Measurement<T>,
    ) -> Values {
        let out = black_box(ctrl).step(machine, reference, measurement);
        values3(&out.command, f64::from(u8::from(out.fault.is_some())))
    }
}

/// Everything the cases need, built once before counting.
pub struct Workload {
    f64: Scalar<f64>,
    f32: Scalar<f32>,
}

impl Workload {
    /// Build the workload; `None` if any setup step fails (reported as a failed run).
    pub fn new() -> Option<Self> {
        Some(Self {
            f64: Scalar::new()?,
            f32: Scalar::new()?,
        })
    }

    /// The prepared controller a case steps (any one for the other cases).
    pub fn fresh(&self, case: Case) -> Slot {
        match (case.precision, case.call) {
            (Precision::F64, Call::CcpmJointFed1kHz) => Slot::JointF64(self.f64.joint_fed),
            (Precision::F32, Call::CcpmJointFed1kHz) => Slot::JointF32(self.f32.joint_fed),
            (Precision::F64, call) => Slot::F64(self.f64.fresh(call)),
            (Precision::F32, call) => Slot::F32(self.f32.fresh(call)),
        }
    }

    /// One call of `case`; its result values. Each call is a function of its
    /// own, so that its stack frame is its own. `slot` is the copy of
    /// [`Workload::fresh`] a controller case steps, made by the caller (so
    /// that neither the copy's instructions nor its stack are the call's).
    pub fn run(&self, case: Case, slot: &mut Slot) -> Values {
        match slot {
            Slot::F64(ctrl) => self.f64.run(case.call, ctrl),
            Slot::F32(ctrl) => self.f32.run(case.call, ctrl),
            Slot::JointF64(ctrl) => self.f64.run_joint_fed(ctrl),
            Slot::JointF32(ctrl) => self.f32.run_joint_fed(ctrl),
        }
    }
}
