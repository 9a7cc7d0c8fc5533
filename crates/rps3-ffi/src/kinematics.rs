//! Kinematics through the C ABI: a machine and model opened once
//! ([`rps3_kinematics_open`]), then inverse kinematics (2.5)–(2.6), forward
//! kinematics by Newton-Raphson (2.21)–(2.26) from a caller's warm start,
//! and the exact length Jacobian ∂l/∂q.
//!
//! Inverse kinematics through the C ABI, and forward kinematics back, by handle:
//!
//! ```
//! use rps3_ffi::kinematics::*;
//! use rps3_ffi::status::RPS3_OK;
//! let k = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
//! assert!(k >= 0);
//! let q = Rps3Pose { z: 0.27, alpha: 0.1, beta: -0.05 };
//! let inv = rps3_inverse(k, q);
//! assert_eq!(inv.status, RPS3_OK);
//! let options = Rps3ForwardOptions { tolerance: 1e-14, max_iterations: 120, check_stroke: 1 };
//! let fk = rps3_forward(k, inv.legs, rps3_kinematics_home(k), options);
//! assert_eq!(fk.status, RPS3_OK);
//! assert!((fk.pose.alpha - 0.1).abs() < 1e-12);
//! assert_eq!(rps3_kinematics_close(k), RPS3_OK);
//! ```

use crate::pool::Pool;
use crate::status::{code, RPS3_E_INVALID, RPS3_OK};
use nalgebra::Vector3;
use rps3_core::kinematics::exact::{AnyModel, ExactModel};
use rps3_core::kinematics::{ForwardOptions, KinematicModel, LegLengths, Pose, ThesisModel};
use rps3_core::machine::Range;
use rps3_core::Machine;

/// Kinematic model code: the thesis's (z along the axis, no parasitic motion).
pub const RPS3_MODEL_THESIS: i32 = 0;
/// Kinematic model code: the exact 3-RPS model (revolute joints tangent to the base circle).
pub const RPS3_MODEL_EXACT: i32 = 1;

/// How many kinematics handles can be open at once.
pub const KINEMATICS_SLOTS: usize = 8;

/// The machine's geometry and limits, SI (m, rad): joints, revolute axes,
/// leg offsets, stroke and workspace. Masses and motion limits are the
/// thesis's (the kinematics do not use them).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rps3Geometry {
    /// Base joint positions `bᵢ` in base coordinates, m: `base_joints[leg][xyz]`.
    pub base_joints: [[f64; 3]; 3],
    /// Platform joint positions `aᵢ` in platform coordinates, m.
    pub platform_joints: [[f64; 3]; 3],
    /// Leg stroke `[min, max]`, m.
    pub stroke: [f64; 2],
    /// Workspace (TOW) range of z, m.
    pub z: [f64; 2],
    /// Workspace range of α, rad.
    pub alpha: [f64; 2],
    /// Workspace range of β, rad.
    pub beta: [f64; 2],
    /// Revolute axis directions `uᵢ` of the base joints, base coordinates,
    /// unit: `revolute_axes[leg][xyz]` ([`Machine::revolute_axis`]; the
    /// exact model's, tangent to the base circle by design).
    pub revolute_axes: [[f64; 3]; 3],
    /// Leg length offsets, m: length = reading + offset
    /// ([`Machine::leg_offset`]; zero by design).
    pub leg_offsets: [f64; 3],
}

impl Rps3Geometry {
    /// The geometry of `machine`.
    pub fn of(machine: &Machine) -> Self {
        let v = |a: &[Vector3<f64>; 3]| a.map(|p| [p.x, p.y, p.z]);
        let r = |r: &Range| [r.min, r.max];
        Self {
            base_joints: v(&machine.base_joint),
            platform_joints: v(&machine.platform_joint),
            stroke: r(&machine.limits.stroke),
            z: r(&machine.limits.z),
            alpha: r(&machine.limits.alpha),
            beta: r(&machine.limits.beta),
            revolute_axes: v(&machine.revolute_axis),
            leg_offsets: machine.leg_offset,
        }
    }

    /// The thesis machine with this geometry. Errors: what
    /// [`Machine::validate`] refuses.
    pub fn machine(&self) -> Result<Machine, i32> {
        let mut m = Machine::thesis();
        let v = |a: &[[f64; 3]; 3]| a.map(|p| Vector3::new(p[0], p[1], p[2]));
        m.base_joint = v(&self.base_joints);
        m.platform_joint = v(&self.platform_joints);
        let r = |x: [f64; 2]| Range::new(x[0], x[1]);
        m.limits.stroke = r(self.stroke);
        m.limits.z = r(self.z);
        m.limits.alpha = r(self.alpha);
        m.limits.beta = r(self.beta);
        m.revolute_axis = v(&self.revolute_axes);
        m.leg_offset = self.leg_offsets;
        m.validate().map_err(|e| code(&e))?;
        Ok(m)
    }
}

/// A pose `(z, α, β)`, m and rad.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Pose {
    /// Platform height, m.
    pub z: f64,
    /// Tilt α about x, rad.
    pub alpha: f64,
    /// Tilt β about y, rad.
    pub beta: f64,
}

impl Rps3Pose {
    /// As the core's pose.
    pub fn pose(&self) -> Pose {
        Pose::new(self.z, self.alpha, self.beta)
    }
    /// From the core's pose.
    pub fn of(q: &Pose) -> Self {
        Self {
            z: q.z(),
            alpha: q.alpha(),
            beta: q.beta(),
        }
    }
}

/// Three leg lengths, m.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Legs {
    /// Legs 1, 2, 3, m.
    pub length: [f64; 3],
}

impl Rps3Legs {
    /// As the core's leg lengths.
    pub fn legs(&self) -> LegLengths {
        let [a, b, c] = self.length;
        LegLengths::new(a, b, c)
    }
    /// From the core's leg lengths.
    pub fn of(l: &LegLengths) -> Self {
        Self {
            length: l.as_array(),
        }
    }
}

/// Three numbers (drive commands, per-leg factors): a C array by value.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Vector {
    /// The components.
    pub v: [f64; 3],
}

/// Result of [`rps3_inverse`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Inverse {
    /// [`RPS3_OK`] or an error code; the lengths are zero on error.
    pub status: i32,
    /// Leg lengths, m.
    pub legs: Rps3Legs,
}

/// Newton-Raphson settings of [`rps3_forward`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rps3ForwardOptions {
    /// Converged when the length residual norm is at most this, m (e.g. 1e-14).
    pub tolerance: f64,
    /// Iteration cap (e.g. 8 for a warm start in a servo cycle, 120 cold).
    pub max_iterations: u32,
    /// Non-zero: refuse lengths outside the stroke before iterating.
    pub check_stroke: i32,
}

impl Rps3ForwardOptions {
    /// The core's options (its divergence and singularity thresholds).
    fn options(&self) -> ForwardOptions {
        ForwardOptions {
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            check_stroke: self.check_stroke != 0,
            ..ForwardOptions::default()
        }
    }
}

/// Result of [`rps3_forward`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Forward {
    /// [`RPS3_OK`], or an error code: singular, not converged (diverged or
    /// the cap reached), limit, invalid. The pose is zero on error.
    pub status: i32,
    /// Newton steps taken (on error: 0).
    pub iterations: u32,
    /// Final length residual norm, m (on error: 0).
    pub residual: f64,
    /// The pose.
    pub pose: Rps3Pose,
}

/// Result of [`rps3_jacobian`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rps3Jacobian {
    /// [`RPS3_OK`] or an error code.
    pub status: i32,
    /// `j[leg][coordinate] = ∂lᵢ/∂qₖ` (m/m for z, m/rad for α, β).
    pub j: [[f64; 3]; 3],
}

/// An opened machine and model.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// The machine.
    pub machine: Machine,
    /// The model.
    pub model: AnyModel,
}

impl Kinematics {
    /// From a geometry and a model code.
    pub fn new(geometry: &Rps3Geometry, model: i32) -> Result<Self, i32> {
        let model = match model {
            RPS3_MODEL_THESIS => AnyModel::Thesis(ThesisModel),
            RPS3_MODEL_EXACT => AnyModel::Exact(ExactModel::default()),
            _ => return Err(RPS3_E_INVALID),
        };
        Ok(Self {
            machine: geometry.machine()?,
            model,
        })
    }
}

static KINEMATICS: Pool<Kinematics, KINEMATICS_SLOTS> = Pool::new();

/// Run `f` on the opened kinematics `handle` (shared with the controller module).
pub(crate) fn with_kinematics<R>(handle: i32, f: impl FnOnce(&Kinematics) -> R) -> Result<R, i32> {
    KINEMATICS.with(handle, |k| f(k))
}

/// The thesis machine's geometry (what `machines/thesis.toml` holds).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_thesis_geometry() -> Rps3Geometry {
    Rps3Geometry::of(&Machine::thesis())
}

/// Open a machine (`geometry`) with a kinematic model (`RPS3_MODEL_*`):
/// its handle (≥ 0), or `RPS3_E_INVALID` (a geometry the core refuses, an
/// unknown model) or `RPS3_E_FULL`.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_kinematics_open(geometry: Rps3Geometry, model: i32) -> i32 {
    match Kinematics::new(&geometry, model) {
        Ok(k) => KINEMATICS.open(k),
        Err(e) => e,
    }
}

/// The machine's home pose (the middle of the workspace, level), or all
/// zero for a handle not open.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_kinematics_home(handle: i32) -> Rps3Pose {
    with_kinematics(handle, |k| Rps3Pose::of(&k.machine.home_pose())).unwrap_or_default()
}

/// Close a kinematics handle.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_kinematics_close(handle: i32) -> i32 {
    KINEMATICS.close(handle)
}

/// A pool call's result folded to one status: the handle's error, or the
/// core's error as its code, or a non-finite result as `RPS3_E_INVALID`.
fn checked<T>(
    r: Result<rps3_core::Result<T>, i32>,
    finite: impl FnOnce(&T) -> bool,
) -> Result<T, i32> {
    match r {
        Ok(Ok(v)) if finite(&v) => Ok(v),
        Ok(Ok(_)) => Err(RPS3_E_INVALID),
        Ok(Err(e)) => Err(code(&e)),
        Err(status) => Err(status),
    }
}

/// Leg readings of pose `q` (the lengths less the geometry's leg offsets:
/// a CNC's joint positions), m. Not checked against the stroke or the
/// workspace (a CNC checks its joint and axis limits itself); errors: a
/// non-finite pose, an exact-model pose the mechanism cannot take.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_inverse(handle: i32, q: Rps3Pose) -> Rps3Inverse {
    let r = with_kinematics(handle, |k| {
        k.model
            .lengths(&k.machine, &q.pose())
            .map(|l| k.machine.reading_of_length(&l))
    });
    match checked(r, LegLengths::is_finite) {
        Ok(l) => Rps3Inverse {
            status: RPS3_OK,
            legs: Rps3Legs::of(&l),
        },
        Err(status) => Rps3Inverse {
            status,
            ..Default::default()
        },
    }
}

/// The pose of leg readings `legs` (joint positions; the geometry's leg
/// offsets are added to give the lengths) by Newton-Raphson from `guess` (the last
/// solution, for a warm start). A singular Jacobian, divergence or the
/// iteration cap is an error, never a pose.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_forward(
    handle: i32,
    legs: Rps3Legs,
    guess: Rps3Pose,
    options: Rps3ForwardOptions,
) -> Rps3Forward {
    let r = with_kinematics(handle, |k| {
        k.model.forward(
            &k.machine,
            &k.machine.length_of_reading(&legs.legs()),
            &guess.pose(),
            &options.options(),
        )
    });
    // The core's solution is always finite (its forward kinematics checks).
    match checked(r, |_| true) {
        Ok(s) => Rps3Forward {
            status: RPS3_OK,
            iterations: s.iterations,
            residual: s.residual,
            pose: Rps3Pose::of(&s.pose),
        },
        Err(status) => Rps3Forward {
            status,
            ..Default::default()
        },
    }
}

/// The exact length Jacobian ∂l/∂q at pose `q`.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_jacobian(handle: i32, q: Rps3Pose) -> Rps3Jacobian {
    let r = with_kinematics(handle, |k| k.model.jacobian(&k.machine, &q.pose()));
    match checked(r, |j| j.iter().all(|x| x.is_finite())) {
        // nalgebra converts column by column: the transpose's columns are j's rows.
        Ok(j) => Rps3Jacobian {
            status: RPS3_OK,
            j: j.transpose().into(),
        },
        Err(status) => Rps3Jacobian {
            status,
            ..Default::default()
        },
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::status::*;
    use rps3_core::kinematics::{inverse_kinematics, length_jacobian};

    fn cold() -> Rps3ForwardOptions {
        Rps3ForwardOptions {
            tolerance: 1e-14,
            max_iterations: 120,
            check_stroke: 1,
        }
    }

    #[test]
    fn inverse_forward_and_jacobian_agree_with_the_core() {
        let m = Machine::thesis();
        let h = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
        assert!(h >= 0);
        let q = Pose::new(0.27, 0.1, -0.05);
        let ik = rps3_inverse(h, Rps3Pose::of(&q));
        assert_eq!(ik.status, RPS3_OK);
        let core = inverse_kinematics(&m, &q).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ik.legs.length, core.length.as_array());
        let fk = rps3_forward(h, ik.legs, Rps3Pose::of(&m.home_pose()), cold());
        assert_eq!(fk.status, RPS3_OK);
        assert!((fk.pose.pose() - q).norm() < 1e-12, "{fk:?}");
        assert!(fk.iterations >= 2 && fk.residual <= 1e-14);
        // Warm start from the answer: no step needed.
        let warm = rps3_forward(h, ik.legs, fk.pose, cold());
        assert_eq!(warm.iterations, 0);
        let j = rps3_jacobian(h, Rps3Pose::of(&q));
        let core_j = length_jacobian(&m, &q);
        for (i, row) in j.j.iter().enumerate() {
            for (k, x) in row.iter().enumerate() {
                assert_eq!(*x, core_j[(i, k)]);
            }
        }
        assert_eq!(rps3_kinematics_close(h), RPS3_OK);
        assert_eq!(rps3_inverse(h, Rps3Pose::of(&q)).status, RPS3_E_HANDLE);
    }

    /// A calibrated geometry at the ABI: the exact model sees its axes, and
    /// joint values are readings (lengths less the offsets) both ways.
    #[test]
    fn calibrated_geometry_reads_and_commands_in_readings() {
        let mut m = Machine::thesis();
        m.leg_offset = [1e-3, -2e-3, 5e-4];
        let tilted = nalgebra::Vector3::new(-0.98, 0.05, 0.1).normalize();
        m.revolute_axis[0] = tilted;
        let h = rps3_kinematics_open(Rps3Geometry::of(&m), RPS3_MODEL_EXACT);
        assert!(h >= 0);
        let q = Pose::new(0.27, 0.1, -0.05);
        let model = AnyModel::Exact(ExactModel::default());
        let lengths = model.lengths(&m, &q).unwrap_or_else(|e| panic!("{e}"));
        let ik = rps3_inverse(h, Rps3Pose::of(&q));
        assert_eq!(ik.status, RPS3_OK);
        for i in 0..3 {
            assert_eq!(ik.legs.length[i], lengths[i] - m.leg_offset[i]);
        }
        // Other axes give other lengths: the axes reached the model.
        let design = model
            .lengths(&Machine::thesis(), &q)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!((design[0] - lengths[0]).abs() > 1e-6);
        let fk = rps3_forward(h, ik.legs, Rps3Pose::of(&m.home_pose()), cold());
        assert_eq!(fk.status, RPS3_OK);
        assert!((fk.pose.pose() - q).norm() < 1e-12, "{fk:?}");
        assert_eq!(rps3_kinematics_close(h), RPS3_OK);
        // A non-unit axis is refused.
        let mut bad = Rps3Geometry::of(&m);
        bad.revolute_axes[1] = [2.0, 0.0, 0.0];
        assert_eq!(rps3_kinematics_open(bad, RPS3_MODEL_EXACT), RPS3_E_INVALID);
    }

    #[test]
    fn errors_are_codes_never_poses() {
        let h = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_EXACT);
        assert!(h >= 0);
        let nan = Rps3Pose {
            z: f64::NAN,
            ..Default::default()
        };
        assert_eq!(rps3_inverse(h, nan).status, RPS3_E_INVALID);
        // Lengths no pose has: the iteration runs off or stalls.
        let impossible = Rps3Legs {
            length: [0.25, 0.25, 0.60],
        };
        let fk = rps3_forward(
            h,
            impossible,
            Rps3Pose::of(&Machine::thesis().home_pose()),
            Rps3ForwardOptions {
                check_stroke: 0,
                ..cold()
            },
        );
        assert!(fk.status < 0, "{fk:?}");
        assert_eq!(fk.pose, Rps3Pose::default());
        // The stroke check, when asked.
        assert_eq!(
            rps3_forward(h, impossible, Rps3Pose::default(), cold()).status,
            RPS3_E_LIMIT
        );
        // A cap of one step from far away is not converged.
        let l = rps3_inverse(h, Rps3Pose::of(&Pose::new(0.29, 0.3, -0.3))).legs;
        let capped = Rps3ForwardOptions {
            max_iterations: 1,
            check_stroke: 0,
            ..cold()
        };
        let home = Rps3Pose::of(&Machine::thesis().home_pose());
        assert_eq!(
            rps3_forward(h, l, home, capped).status,
            RPS3_E_NOT_CONVERGED
        );
        let mut bad = rps3_thesis_geometry();
        bad.stroke = [0.3, 0.2];
        assert_eq!(rps3_kinematics_open(bad, 0), RPS3_E_INVALID);
        assert_eq!(
            rps3_kinematics_open(rps3_thesis_geometry(), 7),
            RPS3_E_INVALID
        );
        assert_eq!(rps3_kinematics_close(h), RPS3_OK);
    }

    #[test]
    fn a_singular_start_is_reported_singular() {
        // A guess with the platform nearly in the base plane: every leg
        // almost horizontal, ∂l/∂z ≈ z/l ≈ 0, det ∂l/∂q ≈ 0.
        let h = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
        let legs = Rps3Legs { length: [0.27; 3] };
        let flat = Rps3Pose {
            z: 1e-12,
            alpha: 0.0,
            beta: 0.0,
        };
        let fk = rps3_forward(h, legs, flat, cold());
        assert_eq!(fk.status, RPS3_E_SINGULAR, "{fk:?}");
        assert_eq!(fk.pose, Rps3Pose::default());
        assert_eq!(rps3_kinematics_close(h), RPS3_OK);
    }
}
