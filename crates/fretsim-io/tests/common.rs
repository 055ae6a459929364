//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The shipped examples directory.
pub fn examples_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// A fresh, empty temporary directory unique to this test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "fretsim-io-test-{tag}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A valid case exercising the common fields; bad cases are text edits of
/// it.
pub const BASE: &str = r#"
name = "base"
seed = 3

[tube]
length_m = 0.617
elements = 30
outer_diameter_m = 0.01588
wall_m = 0.0008
youngs_modulus_pa = 106e9
mass_per_length_kg_per_m = 0.32

[[tube.boundary]]
node = 0
condition = "clamped"

[modes]
per_plane = 12
damping_ratio = 0.01

[[supports]]
name = "tip"
node = 29
geometry = "flat_bar_pair"
clearance_m = 1.0e-4
model = "point"
contact_stiffness_n_per_m = 1.0e6
[supports.friction]
model = "velocity_limited"
mu = 0.1

[[supports]]
name = "mid"
node = 15
geometry = "drilled_hole"
clearance_m = 2.0e-4
[supports.friction]
model = "spring_damper"
mu_static = 0.2
mu_dynamic = 0.1

[excitation]
density_kg_per_m3 = 1.18
velocity_m_per_s = 8.0
drag_coefficient = 1.0
[excitation.lift]
spectrum = "smooth"
phi0 = 1.5e-3
[excitation.drag]
spectrum = "smooth"

[solver]
duration_s = 5.0
transient_s = 0.5
dt_s = 2.0e-6
tolerance = 1.0e-6
max_iterations = 50
"#;
