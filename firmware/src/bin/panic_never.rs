//! The link-time proof that the per-cycle calls cannot panic: this binary
//! runs only them (inverse and forward kinematics, a CCPM, a force-law and
//! a hybrid cycle, in f32 and f64) and its panic handler calls a symbol no
//! library defines, so the link fails while any panic path survives
//! optimisation. Built by `make firmware`; never run.
#![cfg_attr(target_os = "none", no_std, no_main)]

/// On the host there is nothing to prove (and no MCU runtime to link).
#[cfg(not(target_os = "none"))]
fn main() {}

#[cfg(target_os = "none")]
mod mcu {

    #[cfg(not(feature = "find-panics"))]
    use panic_never as _;

    #[cfg(feature = "find-panics")]
    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        #[allow(clippy::empty_loop)]
        loop {}
    }

    use core::hint::black_box;
    use cortex_m_rt::entry;
    use nalgebra::Vector3;
    use rps3_core::control::{
        ComputedTorqueController, Controller, ForceConfig, ForceGains, ForceLaw, ForceProfile,
        HybridConfig, HybridController, HybridGains, JointFed, Measurement, PositionConfig,
        PositionController, PositionLaw, ServoConfig,
    };
    use rps3_core::kinematics::exact::AnyModel;
    use rps3_core::kinematics::{
        inverse_kinematics, leg_lengths, pose_z_axis, ForwardOptions, KinematicModel, LegLengths,
        Pose,
    };
    use rps3_core::trajectory::TrajectorySample;
    use rps3_core::{Machine, Real};

    /// The gains and settings arrive from outside (a configuration block):
    /// `black_box` keeps the optimiser from proving them valid.
    fn cycles<T: Real, C: Controller<T>>(machine: &Machine<T>, ctrl: &mut C) -> T {
        let q = black_box(Pose::new(T::of(0.27), T::of(0.1), T::of(-0.05)));
        let reference = TrajectorySample {
            q,
            qd: black_box(Vector3::zeros()),
            qdd: black_box(Vector3::zeros()),
        };
        let lengths = black_box(leg_lengths(machine, &q));
        ctrl.reset(machine, &q, &lengths);
        let measurement = Measurement {
            lengths: black_box(lengths),
            contact_force: black_box(Some(Vector3::zeros())),
        };
        let out = ctrl.step(machine, &reference, &measurement);
        out.command[0] + out.diagnostics.pose[1]
    }

    fn per_cycle<T: Real>(m64: &Machine) -> T {
        let machine: Machine<T> = black_box(m64.cast());
        let q = black_box(Pose::new(T::of(0.27), T::of(0.1), T::of(-0.05)));
        let lengths: LegLengths<T> = leg_lengths(&machine, &q);
        let mut sum = lengths[0];
        if let Ok(g) = inverse_kinematics(&machine, &q) {
            sum += g.length[1];
        }
        if let Ok(s) =
            black_box(AnyModel::default()).forward(&machine, &lengths, &q, &ForwardOptions::servo())
        {
            sum += s.pose[2];
        }
        let gains = black_box(rps3_core::control::ContourGains {
            position: rps3_core::control::PidGains::new(1e4, 1e3, 0.0),
            contour: rps3_core::control::PidGains::new(1e4, 1e3, 0.0),
            precompensation_p: 5.0,
            precompensation_i: 1.0,
        });
        // Every law, option and model stays possible: the settings are opaque.
        let model = black_box(AnyModel::default());
        let law = black_box(PositionLaw::Ccpm);
        if let Ok(mut c) = PositionController::new(
            model,
            black_box(
                PositionConfig::new(law, gains, black_box(ServoConfig::new(1e-3, 0.5))).cast::<T>(),
            ),
        ) {
            sum += cycles(&machine, &mut c);
            // The same law fed joint commands.
            let forward = c.config.forward;
            let mut fed = JointFed::new(machine, model, c, T::of(1e-3), forward);
            if fed.reset(&lengths, &lengths).is_ok() {
                sum += fed.cycle(&black_box(lengths), &lengths).command[1];
            }
        }
        let force = black_box(ForceGains {
            kp: 400.0,
            kv: 40.0,
            contour_p: 100.0,
            contour_i: 10.0,
            precompensation_p: 5.0,
            precompensation_i: 1.0,
        });
        if let Ok(mut c) = ComputedTorqueController::new(
            model,
            black_box(ForceConfig::new(black_box(ForceLaw::FcCcpm), force).cast::<T>()),
        ) {
            sum += cycles(&machine, &mut c);
        }
        let hybrid = HybridConfig::new(
            black_box(HybridGains::default()),
            pose_z_axis(),
            ForceProfile::Constant(10.0),
        );
        if let Ok(mut c) = HybridController::new(model, black_box(hybrid.cast::<T>())) {
            sum += cycles(&machine, &mut c);
        }
        sum
    }

    #[entry]
    fn main() -> ! {
        let m = black_box(Machine::thesis());
        black_box(per_cycle::<f32>(&m));
        black_box(per_cycle::<f64>(&m));
        cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_SUCCESS);
        #[allow(clippy::empty_loop)]
        loop {}
    }
}
