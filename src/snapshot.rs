//! What a backend hands the outputs at an output time: positions (scene order, f64) and the
//! named per-particle fields. Outputs, probes, frames and images read positions from here,
//! never from the setup, because a moving body's particles are not where they started.
//!
//! A conduction scene's snapshot holds the static positions and the temperatures; a scene with
//! motion adds the [`Motion`] fields (velocity, displacement, density, pressure, von Mises).

use glam::DMat3;

use crate::effects::motion_fields::{MotionFields, MotionMaterial};
use crate::physics::material::{von_mises, Elastic};
use crate::setup::State;

/// A per-particle field an output can show. Vectors (velocity, displacement) are drawn by
/// their magnitude; `final.csv` and VTU frames carry their components.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum FieldName {
    #[default]
    Temperature,
    Velocity,
    Displacement,
    Density,
    Pressure,
    VonMises,
    /// Effective plastic strain (a scene with a plastic material).
    PlasticStrain,
}

impl FieldName {
    pub const ALL: [FieldName; 7] = [
        FieldName::Temperature,
        FieldName::Velocity,
        FieldName::Displacement,
        FieldName::Density,
        FieldName::Pressure,
        FieldName::VonMises,
        FieldName::PlasticStrain,
    ];
    pub const NAMES: &'static str =
        "temperature, velocity, displacement, density, pressure, von_mises, plastic_strain";

    pub fn from_name(name: &str) -> Option<FieldName> {
        FieldName::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The name in scene files, `final.csv` headers and VTU arrays.
    pub fn name(self) -> &'static str {
        match self {
            FieldName::Temperature => "temperature",
            FieldName::Velocity => "velocity",
            FieldName::Displacement => "displacement",
            FieldName::Density => "density",
            FieldName::Pressure => "pressure",
            FieldName::VonMises => "von_mises",
            FieldName::PlasticStrain => "plastic_strain",
        }
    }

    /// Whether only a scene with a plastic material has this field.
    pub fn needs_plasticity(self) -> bool {
        self == FieldName::PlasticStrain
    }

    /// Whether only a scene whose particles move has this field.
    pub fn needs_motion(self) -> bool {
        self != FieldName::Temperature
    }

    /// What an image's caption calls it (a vector by its magnitude).
    pub fn caption(self) -> &'static str {
        match self {
            FieldName::Temperature => "temperature",
            FieldName::Velocity => "speed |v|",
            FieldName::Displacement => "displacement |u|",
            FieldName::Density => "density",
            FieldName::Pressure => "pressure",
            FieldName::VonMises => "von Mises stress",
            FieldName::PlasticStrain => "effective plastic strain",
        }
    }

    /// The caption's unit when the scene gives none: calor never converts units, so the
    /// default names the dimension (temperature T, length L, time t, mass M, force F).
    pub fn default_unit(self) -> &'static str {
        match self {
            FieldName::Temperature => "T",
            FieldName::Velocity => "L/t",
            FieldName::Displacement => "L",
            FieldName::Density => "M/L^3",
            FieldName::Pressure | FieldName::VonMises => "F/L^2",
            FieldName::PlasticStrain => "1",
        }
    }
}

/// The fields of a scene whose particles move, scene order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Motion {
    pub velocity: Vec<[f64; 3]>,
    /// `x - x0`, from the reference (initial) position.
    pub displacement: Vec<[f64; 3]>,
    pub density: Vec<f64>,
    /// `p = K (rho / rho_T - 1)`, positive in compression (0 for a material without elastic
    /// constants).
    pub pressure: Vec<f64>,
    /// `sqrt(3/2 S:S)` of the deviatoric stress.
    pub von_mises: Vec<f64>,
    /// A scene with plasticity: effective plastic strain and its rate over the last step.
    pub plastic: Option<Plastic>,
}

/// The plastic fields of a scene with a plastic material (issue 9), scene order; 0 on the
/// particles of an elastic material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plastic {
    pub plastic_strain: Vec<f64>,
    pub plastic_strain_rate: Vec<f64>,
}

/// What a mechanics backend keeps per particle (scene order), from which [`Motion`] derives
/// the derived fields (contract "Fields"). `rest_density` is `rho0`, `theta` the thermal log
/// strain (the EOS is about `rho_T = rho0 exp(-3 theta)`); `deviatoric` is `S` as
/// `(xx, yy, zz, xy, yz, zx)`.
pub struct MotionState<'a> {
    pub position: &'a [[f64; 3]],
    pub reference: &'a [[f64; 3]],
    pub velocity: &'a [[f64; 3]],
    pub density: &'a [f64],
    pub rest_density: &'a [f64],
    pub theta: &'a [f64],
    pub deviatoric: &'a [[f64; 6]],
    /// Each particle's material index into `elastic`.
    pub material: &'a [u32],
    /// Per material, its elastic constants (`None`: it carries no stress).
    pub elastic: &'a [Option<Elastic>],
}

/// The symmetric tensor of `(xx, yy, zz, xy, yz, zx)`.
pub fn tensor(s: &[f64; 6]) -> DMat3 {
    DMat3::from_cols_array(&[s[0], s[3], s[5], s[3], s[1], s[4], s[5], s[4], s[2]])
}

impl Motion {
    /// The output fields of a mechanics state (`p` by `Elastic::pressure_thermal`, the EOS
    /// at `rho_T`; von Mises by `physics::material::von_mises`).
    pub fn of(s: &MotionState) -> Motion {
        let n = s.position.len();
        let mut m = Motion {
            velocity: s.velocity.to_vec(),
            displacement: Vec::with_capacity(n),
            density: s.density.to_vec(),
            pressure: Vec::with_capacity(n),
            von_mises: Vec::with_capacity(n),
            plastic: None,
        };
        for i in 0..n {
            let (x, x0) = (s.position[i], s.reference[i]);
            m.displacement
                .push([x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]]);
            let elastic = s.elastic[s.material[i] as usize];
            m.pressure.push(elastic.map_or(0.0, |e| {
                e.pressure_thermal(s.density[i], s.rest_density[i], s.theta[i])
            }));
            m.von_mises.push(von_mises(tensor(&s.deviatoric[i])));
        }
        m
    }

    /// The scalar of a motion field (vectors by magnitude); `None` for temperature.
    pub fn scalar(&self, field: FieldName) -> Option<std::borrow::Cow<'_, [f64]>> {
        use std::borrow::Cow;
        Some(match field {
            FieldName::Temperature => return None,
            FieldName::Velocity => Cow::Owned(magnitude(&self.velocity)),
            FieldName::Displacement => Cow::Owned(magnitude(&self.displacement)),
            FieldName::Density => Cow::Borrowed(&self.density),
            FieldName::Pressure => Cow::Borrowed(&self.pressure),
            FieldName::VonMises => Cow::Borrowed(&self.von_mises),
            FieldName::PlasticStrain => Cow::Borrowed(&self.plastic.as_ref()?.plastic_strain),
        })
    }

    /// With the plastic fields of the CPU backend.
    pub fn with_plastic(mut self, p: &crate::effects::plasticity::cpu::PlasticFields) -> Motion {
        self.plastic = Some(Plastic {
            plastic_strain: p.plastic_strain.clone(),
            plastic_strain_rate: p.plastic_strain_rate.clone(),
        });
        self
    }

    /// The output fields of the CPU backend's motion state (`cpu::motion`).
    pub fn of_fields(state: &State, fields: &MotionFields, materials: &[MotionMaterial]) -> Motion {
        let elastic: Vec<Option<Elastic>> = materials.iter().map(|m| Some(m.elastic)).collect();
        Motion::of(&MotionState {
            position: &state.position,
            reference: &fields.reference,
            velocity: &fields.velocity,
            density: &state.density,
            rest_density: &fields.rest_density,
            theta: &fields.theta,
            deviatoric: &fields.stress,
            material: &state.material,
            elastic: &elastic,
        })
    }
}

/// Positions and fields at one time, scene order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    pub position: Vec<[f64; 3]>,
    pub temperature: Vec<f64>,
    /// Present when the scene's particles move (`[mechanics]` or `[motion]`).
    pub motion: Option<Motion>,
}

fn magnitude(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter()
        .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
        .collect()
}

impl Snapshot {
    /// A body at rest: positions and temperatures only.
    pub fn at_rest(position: Vec<[f64; 3]>, temperature: Vec<f64>) -> Snapshot {
        Snapshot {
            position,
            temperature,
            motion: None,
        }
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The scalar an image draws for `field` (vectors by magnitude); `None` for a motion field
    /// of a body at rest.
    pub fn scalar(&self, field: FieldName) -> Option<std::borrow::Cow<'_, [f64]>> {
        match field {
            FieldName::Temperature => Some(std::borrow::Cow::Borrowed(&self.temperature)),
            _ => self.motion.as_ref()?.scalar(field),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_only_temperature_is_static() {
        for f in FieldName::ALL {
            assert_eq!(FieldName::from_name(f.name()), Some(f));
            assert!(FieldName::NAMES.contains(f.name()));
            assert_eq!(f.needs_motion(), f != FieldName::Temperature);
        }
        assert_eq!(FieldName::from_name("stress"), None);
    }

    #[test]
    fn motion_fields_follow_the_eos_and_von_mises() {
        let e = Elastic::from_youngs(2.0e11, 0.3);
        // Uniaxial deviator of sigma_xx = s: S = s (2/3, -1/3, -1/3), J = |s|.
        let s = 3.0e6;
        let st = MotionState {
            position: &[[1.0, 2.0, 3.5], [0.0; 3]],
            reference: &[[1.0, 2.0, 3.0], [0.0; 3]],
            velocity: &[[3.0, 4.0, 0.0], [0.0; 3]],
            density: &[7850.0 * 1.001, 1000.0],
            // theta = 0.01: rho_T = rho0 exp(-0.03) = rho, so no pressure.
            rest_density: &[7850.0 * 1.001 * (0.03f64).exp(), 1000.0],
            theta: &[0.01, 0.0],
            deviatoric: &[
                [2.0 * s / 3.0, -s / 3.0, -s / 3.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0, 0.0, 5.0],
            ],
            material: &[0, 1],
            elastic: &[Some(e), None],
        };
        let m = Motion::of(&st);
        assert_eq!(m.displacement[0], [0.0, 0.0, 0.5]);
        assert!(m.pressure[0].abs() <= 1e-9 * e.bulk, "{}", m.pressure[0]);
        let mut compressed = st.density.to_vec();
        compressed[0] *= 1.001;
        let m2 = Motion::of(&MotionState {
            density: &compressed,
            ..st
        });
        assert!((m2.pressure[0] - e.bulk * 0.001).abs() <= 1e-9 * e.bulk * 0.001);
        assert!((m.von_mises[0] - s).abs() <= 1e-9 * s);
        // Pure shear tau: J = sqrt(3) tau; no elastic constants, no pressure.
        assert!((m.von_mises[1] - 5.0 * 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(m.pressure[1], 0.0);
        let snap = Snapshot {
            position: st.position.to_vec(),
            temperature: vec![1.0, 2.0],
            motion: Some(m),
        };
        assert_eq!(snap.scalar(FieldName::Velocity).unwrap()[0], 5.0);
        assert_eq!(snap.scalar(FieldName::Displacement).unwrap()[0], 0.5);
        let rest = Snapshot::at_rest(vec![[0.0; 3]], vec![1.0]);
        assert!(rest.scalar(FieldName::Pressure).is_none());
        assert_eq!(&*rest.scalar(FieldName::Temperature).unwrap(), &[1.0]);
    }
}
