//! GPU twin of `integrate_motion` (`shaders/integrate_motion.wgsl`): `kick` (velocity,
//! conditions, stress, and without XSPH positions and density), with XSPH `drift` (positions
//! into a scratch: neighbours read the old ones) and `settle` (positions and density), then
//! `confine` (the escape record), each per particle.

use crate::error::Result;
use crate::gpu::buffers::{module, Bind, Plan};
use crate::gpu::motion::{MotionFields, MotionPipe};
use crate::gpu::GpuContext;

pub const NAME: &str = "integrate_motion";

pub struct IntegrateMotion {
    kick: MotionPipe,
    drift: Option<(MotionPipe, MotionPipe)>,
    confine: MotionPipe,
    n: u64,
}

impl IntegrateMotion {
    pub fn new(ctx: &GpuContext, f: &MotionFields) -> Result<IntegrateMotion> {
        let m = module(ctx, "integrate_motion.wgsl", &crate::gpu::source(NAME))?;
        use Bind::*;
        let step = Some((
            &f.steps,
            std::mem::size_of::<crate::gpu::params::MotionStep>() as u64,
        ));
        let kick = f.pipe(
            ctx,
            &m,
            "kick",
            &[
                (0, Uniform),
                (1, ReadWrite),
                (2, ReadWrite),
                (3, ReadWrite),
                (6, ReadWrite),
                (7, ReadWrite),
                (9, Read),
                (12, Read),
                (13, Read),
                (19, Read),
                (20, ReadWrite),
                (21, Read),
                (22, Uniform),
                (26, ReadWrite),
                (27, Read),
            ],
            step,
        );
        let drift = (f.settings.xsph > 0.0).then(|| {
            (
                f.pipe(
                    ctx,
                    &m,
                    "drift",
                    &[
                        (0, Uniform),
                        (16, Read),
                        (1, ReadWrite),
                        (2, ReadWrite),
                        (3, ReadWrite),
                        (10, ReadWrite),
                        (21, Read),
                        (22, Uniform),
                        (26, ReadWrite),
                    ],
                    step,
                ),
                f.pipe(
                    ctx,
                    &m,
                    "settle",
                    &[
                        (0, Uniform),
                        (1, ReadWrite),
                        (2, ReadWrite),
                        (9, Read),
                        (10, ReadWrite),
                        (22, Uniform),
                        (26, ReadWrite),
                    ],
                    step,
                ),
            )
        });
        let confine = f.pipe(
            ctx,
            &m,
            "confine",
            &[
                (0, Uniform),
                (1, ReadWrite),
                (3, ReadWrite),
                (22, Uniform),
                (26, ReadWrite),
                (28, Read),
            ],
            step,
        );
        Ok(IntegrateMotion {
            kick,
            drift,
            confine,
            n: f.p.n as u64,
        })
    }

    /// With the step record at `offset`.
    pub fn record(&self, plan: &mut Plan, offset: u32) {
        self.kick.record(plan, NAME, self.n, offset);
        if let Some((drift, settle)) = &self.drift {
            drift.record(plan, NAME, self.n, offset);
            settle.record(plan, NAME, self.n, offset);
        }
        self.confine.record(plan, NAME, self.n, offset);
    }
}
