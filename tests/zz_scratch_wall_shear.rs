use rheosph::case::Case;
use rheosph::dim::Vector;
use std::path::Path;

const SHEAR_BLOCK: &str = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, 0.0]
end_time_s = 1.0
output_interval_s = 1.0
[material]
model = "newtonian"
mu_pa_s = 10.0
density_kg_m3 = 1000.0
[sph]
sound_speed_m_s = 10.0
hydrostatic_init = false
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.2, 0.2]
[[walls]]
kind = "panel"
origin_m = [0.0, 0.0]
edges_m = [[0.2, 0.0]]
condition = "no-slip"
[output]
vtk = false
"#;

#[test]
#[ignore]
fn scratch_wall_shear_rate() {
    let case = Case::from_toml(SHEAR_BLOCK, Path::new("t.toml")).unwrap();
    let mut sim = rheosph::run::build::<2>(&case, Path::new("t.toml")).unwrap();
    let a = 3.0;
    for i in 0..sim.setup.fluid.len() {
        let y = sim.setup.fluid.x[i][1];
        sim.setup.fluid.v[i] = Vector::<2>::new(a * y, 0.0);
    }
    sim.evaluate();
    let mut rows: std::collections::BTreeMap<i64, (f64, f64, usize)> = Default::default();
    for i in 0..sim.setup.fluid.len() {
        let x = sim.setup.fluid.x[i];
        if x[0] > 0.06 && x[0] < 0.14 {
            let k = (x[1] * 1000.0).round() as i64;
            let e = rows.entry(k).or_default();
            e.0 += sim.derived[i].gamma_dot;
            e.1 += sim.acc[i][0];
            e.2 += 1;
        }
    }
    for (k, (g, ax, n)) in rows.iter().take(6) {
        eprintln!(
            "y {} mm: gamma_dot/a {:.4}, a_x {:.4e}",
            k,
            g / *n as f64 / a,
            ax / *n as f64
        );
    }
}
