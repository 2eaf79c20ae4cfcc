//! Built-in scenes: the files in `scenes/`, compiled in so they work from any directory.

pub struct Builtin {
    pub name: &'static str,
    pub summary: &'static str,
    pub text: &'static str,
}

pub const ALL: &[Builtin] = &[
    Builtin {
        name: "bar-dirichlet",
        summary:
            "The paper's example 1: bar 0.1 x 0.1 x 1.0, left layer held at T = 1 (analytic case 1)",
        text: include_str!("../../scenes/bar-dirichlet.toml"),
    },
    Builtin {
        name: "bar-flux",
        summary:
            "The paper's example 1 with a constant flux q = 1 into the left face (analytic case 2)",
        text: include_str!("../../scenes/bar-flux.toml"),
    },
    Builtin {
        name: "two-blocks",
        summary: "Two materials in contact, k ratio 100: contact temperature (analytic case 3)",
        text: include_str!("../../scenes/two-blocks.toml"),
    },
    Builtin {
        name: "gaussian",
        summary: "3-D Gaussian pulse spreading in a cube (analytic case 4)",
        text: include_str!("../../scenes/gaussian.toml"),
    },
    Builtin {
        name: "layered-slab",
        summary: "Three layers in series (k = 1, 10, 0.1), ends held: steady profile and heat rate",
        text: include_str!("../../scenes/layered-slab.toml"),
    },
    Builtin {
        name: "noise",
        summary: "Random temperature noise in an isolated cube: energy, maximum principle (case 5)",
        text: include_str!("../../scenes/noise.toml"),
    },
    Builtin {
        name: "expansion-cube",
        summary: "The seed's example 2: a free unit cube heated by a load curve (MULT 0.5): diagonal 1.414 -> 2.016",
        text: include_str!("../../scenes/expansion-cube.toml"),
    },
    Builtin {
        name: "constrained-expansion",
        summary: "A bar held axially at both ends, heated by dT: sigma_xx = -E alpha dT",
        text: include_str!("../../scenes/constrained-expansion.toml"),
    },
    Builtin {
        name: "elastic-wave",
        summary: "A velocity pulse along a laterally confined bar: front speed sqrt((K + 4G/3)/rho)",
        text: include_str!("../../scenes/elastic-wave.toml"),
    },
    Builtin {
        name: "rod-impact",
        summary: "A confined rod at v0 onto a held face: sigma = rho c v0 behind the front",
        text: include_str!("../../scenes/rod-impact.toml"),
    },
    Builtin {
        name: "oscillating-plate",
        summary: "Gray, Monaghan & Swift 2001's clamped plate in its first bending mode: period 0.254",
        text: include_str!("../../scenes/oscillating-plate.toml"),
    },
    Builtin {
        name: "moving-bar",
        summary: "The seed bar translating rigidly: the same temperatures as bar-dirichlet",
        text: include_str!("../../scenes/moving-bar.toml"),
    },
    Builtin {
        name: "taylor-bar",
        summary: "Wilkins & Guinan copper Taylor bar (bilinear) at 227 m/s onto a rigid wall: length 21.42-21.48 mm, impact radius 7.1-7.3 mm",
        text: include_str!("../../scenes/taylor-bar.toml"),
    },
    Builtin {
        name: "taylor-bar-jc",
        summary: "Johnson & Cook OFHC copper Taylor test at 190 m/s, adiabatic: length 16.2 mm, largest diameter 13.56 mm",
        text: include_str!("../../scenes/taylor-bar-jc.toml"),
    },
];

pub fn get(name: &str) -> Option<&'static Builtin> {
    ALL.iter().find(|b| b.name == name)
}
