//! The text of `report.md`: written for readers who know fresh concrete, not the code, and
//! standing alone (it points to nothing outside the report folder).

use super::figures::{label, Figure};
use super::{parts, reached_end, vmax, LflowRun, Study, PAPER_DX_M, PRESETS};
use crate::lflow::statements::{eta_t_reach, Count, Scored, Verdict};
use rheosph_engine::model::walls::WallCondition;
use std::fmt::Write as _;

/// The flow-table spread diameters of Table 1 (mm), which the presets do not carry.
const SPREAD_MM: [f64; 3] = [168.0, 205.0, 208.0];

/// A number of a case's material table, e.g. `beta_s`.
fn material_key<'a>(runs: &'a [LflowRun], name: &str, key: &str) -> Option<&'a serde_json::Value> {
    runs.iter()
        .find(|r| r.name == name)
        .and_then(|r| r.summary.case.get("material"))
        .and_then(|m| m.get(key))
}

/// The `[sph]` key of the first run, as text.
fn sph_key(runs: &[LflowRun], key: &str) -> Option<String> {
    let v = runs.first()?.summary.case.get("sph")?.get(key)?;
    Some(v.as_str().map_or_else(|| v.to_string(), str::to_string))
}

/// The whole report.
pub(super) fn report(
    study: &Study,
    runs: &[LflowRun],
    findings: &[Scored],
    figures: &[Figure],
    wall_s: f64,
) -> String {
    let mut md = String::new();
    header(&mut md, study, runs, findings, wall_s);
    the_test(&mut md);
    mortars(&mut md, runs);
    methods(&mut md, study, runs);
    geometry(&mut md, study);
    resolution(&mut md, study, runs);
    results(&mut md, study, runs);
    findings_table(&mut md, findings);
    why(&mut md, study, runs, findings);
    md.push_str("\n## Figures\n\n");
    for f in figures {
        let _ = writeln!(md, "{}\n\n![{}]({})\n", f.caption, f.file, f.file);
    }
    files(&mut md);
    md
}

fn header(md: &mut String, study: &Study, runs: &[LflowRun], findings: &[Scored], wall_s: f64) {
    let dx_mm = 1e3 * study.dx_m;
    md.push_str("# The L-flow test of fresh mortar: rheosph against Cao & Li (2017)\n\n");
    md.push_str(
        "This report repeats the simulations of G. Cao and Z. Li, \"Numerical flow simulation \
         of fresh concrete with viscous granular material model and smoothed particle \
         hydrodynamics\", Cement and Concrete Research 100 (2017) 263-274 (\"the paper\"), with \
         the simulator rheosph: three fresh mortars (series No.1-3) in the L-flow test, each \
         with the VGM model, with the Bingham model, and with the VGM model but without slip \
         resistance at the walls, nine runs in all. It then checks the paper's findings one by \
         one.\n\n",
    );
    let coarse = study.dx_m > 1.01 * PAPER_DX_M;
    if coarse {
        let _ = writeln!(
            md,
            "> **Resolution of this report: particle spacing dx = {dx_mm:.1} mm, {:.1} times \
             coarser than the paper's 3.2 mm** ({} particles per mortar here, 2376 in the \
             paper). At this spacing the flow distances show that the study runs; they are not \
             results, and even the order of the mortars can change (see Resolution). Run \
             `rheosph lflow` without `--dx` for the paper's resolution.\n",
            study.dx_m / PAPER_DX_M,
            runs.first().map_or(0, |r| r.summary.fluid_particles)
        );
    }
    let t_end = runs
        .iter()
        .map(|r| r.summary.final_time_s)
        .fold(0.0, f64::max);
    md.push_str("**In short.** ");
    let d = |n: &str| {
        runs.iter()
            .find(|r| r.name == n)
            .map_or("-".to_string(), |r| {
                format!("{:.3} m", r.summary.final_flow_distance_m)
            })
    };
    let _ = write!(
        md,
        "The runs went to at most {t_end:.2} s of flow at dx = {dx_mm:.1} mm. Final flow \
         distances with the VGM model: No.1 {}, No.2 {}, No.3 {}; with the Bingham model {}, {}, \
         {}. ",
        d("series1_vgm"),
        d("series2_vgm"),
        d("series3_vgm"),
        d("series1_bingham"),
        d("series2_bingham"),
        d("series3_bingham"),
    );
    let _ = writeln!(
        md,
        "{} (table \"The paper's findings\").\n",
        capitalise(&Count::of(findings).sentence())
    );
    let _ = writeln!(
        md,
        "Contents: The test; The mortars (Tables 1 and 2); How the flow is simulated; Geometry \
         and its assumptions; Resolution and its known effect; Results; The paper's findings; \
         Why some findings are not reproduced; Figures; The files in this folder. The whole \
         report took {wall_s:.1} s of wall time, {} run(s) at a time with {} thread(s) each.\n",
        study.opts.jobs, study.opts.threads_per_job
    );
}

fn the_test(md: &mut String) {
    md.push_str(
        "## The test\n\n\
         In the L-flow test the mortar fills the vertical section of an L-shaped box behind a \
         sliding gate. The gate is lifted, the mortar flows out under it into the horizontal \
         channel, and the flow distance along the channel floor is recorded against time until \
         the flow stops. The paper tested three mortars (the mean of three tests each; Figs. 5 \
         and 6) and simulated them with SPH (Figs. 7-12). It counts a flow as stopped when the \
         flow velocity falls below 0.015 m/s. The paper publishes its measured and computed \
         curves only as figures, without numbers, so this report compares with what its text \
         states: the flow distances increase with W/C (No.1 shortest, No.2 and No.3 close, about \
         0.6 m), No.3 flows fastest, its VGM errors against the experiment are within about \
         +-12 % (Bingham -20 % to +22 %) for No.1 and No.2 and within +-11 % for No.3, and the \
         statements quoted beside each finding below.\n\n",
    );
}

fn mortars(md: &mut String, runs: &[LflowRun]) {
    md.push_str(
        "## The mortars (Tables 1 and 2)\n\n\
         Three mortars of ordinary Portland cement and sea sand with a high-range water reducing \
         and retarding admixture (SP); sand-cement ratio and admixture dosage are fixed, the \
         water-cement ratio W/C varies. No.1 is the stiffest, No.3 the most fluid, as their \
         flow-table spreads show.\n\n\
         Table 1, mix proportions (unit masses in kg/m³; the density is their sum):\n\n\
         | No. | W/C | S/C | SP/C (%) | water | cement | sand | SP | density (kg/m³) | flow-table spread (mm) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (k, p) in PRESETS.iter().enumerate() {
        let d = p.data();
        let [w, c, s, sp] = d.unit_masses_kg_m3;
        let _ = writeln!(
            md,
            "| {} | {:.2} | {:.1} | {:.1} | {w} | {c} | {s} | {sp} | {} | {} |",
            k + 1,
            w / c,
            s / c,
            100.0 * sp / c,
            d.density_kg_m3,
            SPREAD_MM[k]
        );
    }
    md.push_str(
        "\nTable 2, the rheological parameters the runs use (measured by the paper with its \
         RSNS ring-shear rheometer; standard deviation under 10 %):\n\n\
         | No. | τf (Pa) | γ̇f (1/s) | η (Pa s) | Cw1 (Pa) | φ (rad) | θf (rad) | κ | σn (Pa) | τ0 (Pa) | ηb (Pa s) | τsy (Pa) | ηs |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (k, p) in PRESETS.iter().enumerate() {
        let d = p.data();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            k + 1,
            d.tau_f_pa,
            d.gamma_dot_f_s,
            d.eta_pa_s,
            d.c_w1_pa,
            d.phi_rad,
            d.theta_f_rad,
            d.kappa,
            d.sigma_n_pa,
            d.tau0_pa,
            d.eta_b_pa_s,
            d.tau_sy_pa,
            d.eta_s_pa_s_per_m
        );
    }
    let beta = material_key(runs, "series1_bingham", "beta_s")
        .and_then(|v| v.as_f64())
        .map_or("the case's".to_string(), |b| format!("{b} s"));
    let eta_pre: Vec<String> = PRESETS
        .iter()
        .map(|p| format!("{:.0}", p.data().tau_f_pa / p.data().gamma_dot_f_s))
        .collect();
    let _ = writeln!(
        md,
        "\nVGM model: τf is the failure limit (the shear stress at which the particle structure \
         breaks), measured at the normal stress σn of the same row (Eq. 18 gives it at any \
         other σn); γ̇f the shear rate at failure, which sets the viscosity before failure, \
         τf/γ̇f = {} Pa s for No.1-3; η the essential viscosity of the paste; Cw1 the shear \
         resistance of the water films; φ the inter-particle friction angle; θf the mean \
         particle contact angle at failure; κ how fast that angle falls with shearing. Bingham \
         model: yield stress τ0 and plastic viscosity ηb, measured with the same rheometer; its \
         regularisation parameter β (Eq. 15) is not in the paper, the runs use {beta}. \
         Boundary (slip) model, Eq. 20: slip yield stress τsy and slip viscosity ηs (the paper \
         prints ηs in Pa s; see the next section for how it is read).\n",
        eta_pre.join(", ")
    );
}

fn methods(md: &mut String, study: &Study, runs: &[LflowRun]) {
    let law = material_key(runs, "series1_vgm", "slip_law")
        .and_then(|v| v.as_str())
        .unwrap_or("pa-s-per-m");
    let layer_mm = material_key(runs, "series1_vgm", "slip_layer_m")
        .and_then(|v| v.as_f64())
        .map(|d| 1e3 * d);
    let slip_reading = if law == "pa-s-over-delta" {
        match layer_mm {
            Some(d) => format!(
                "ηs is read as printed, in Pa s, over a slip layer δ = {d:.1} mm thick (τs = τsy + \
                 ηs v/δ): a lubricating layer of paste between the wall and the mortar; the paper \
                 gives no thickness, and {d:.1} mm is the wall distance of the first particle row \
                 at the paper's own spacing and within the 1-2.5 mm of lubricating mortar that \
                 Neville gives for pumped concrete"
            ),
            None => {
                "ηs is read as printed, in Pa s, over a slip-layer thickness δ of the order of \
                     the particle spacing (τs = τsy + ηs v/δ, δ the wall distance of the \
                     particle)"
                    .to_string()
            }
        }
    } else {
        format!(
            "ηs is read in Pa s/m, a stress per slip velocity (τs = τsy + ηs v), which makes the \
             resistance a few pascals; read as printed, in Pa s over a slip layer about one \
             particle spacing thick, it would be about {:.0} times larger",
            1.0 / PAPER_DX_M
        )
    };
    let reading_text = if law == "pa-s-over-delta" {
        "This is the reading of Eq. 20 that the project's reading study of the paper's vague \
         points chose, scoring the readings with the same statements as the table \"The \
         paper's findings\" below; what it gives here is in that table."
    } else {
        "The project's reading study of the paper's vague points found the as-printed reading \
         (Pa s over a slip layer) better."
    };
    let gate_text = match study.geometry.gate_condition {
        Some(WallCondition::FreeSlip) => {
            " (the rising gate is smooth: with Eq. 20 on it, a gate rising at 0.1 m/s drags \
             with a stress several times what the column's weight and yield stress hold, and \
             hauls mortar up out of the box, which the test does not show)"
        }
        _ => " and the gate",
    };
    let sigma = sph_key(runs, "sigma_n").unwrap_or_else(|| "overburden".into());
    let sigma_text = match sigma.as_str() {
        "overburden" => "the weight of the mortar above the particle, ρ g times its depth below \
                         the free surface"
            .to_string(),
        "pressure" => "the particle's (smoothed) pressure".to_string(),
        "table2" => "Table 2's σn, the same everywhere".to_string(),
        "overburden-surcharge" => "the weight of the mortar above the particle plus Table 2's \
                                   apparent surcharge of 252 Pa"
            .to_string(),
        other => format!("set by `sigma_n = {other}`"),
    };
    let scheme = sph_key(runs, "scheme").unwrap_or_default();
    let _ = write!(
        md,
        "## How the flow is simulated\n\n\
         **Particles (SPH, the paper's Section 2).** The mortar is not meshed: it is a set of \
         particles, each with a fixed mass, its density, velocity and material state, in a \
         vertical slice along the channel (2D, as the paper's 2376 particles). A quantity at a \
         particle is a weighted average over its neighbours within two smoothing lengths (the \
         cubic spline kernel, Eqs. 4-8; smoothing length 1.3 dx), and the balances of mass and \
         momentum (Eqs. 1-2) become sums over the neighbours (Eqs. 9-10). The pressure follows \
         the density through a stiff equation of state (weakly compressible SPH, Eq. 11), so \
         the mortar compresses by about a per cent at most; a small artificial viscosity \
         (Eq. 12) damps oscillations between particles. Walls and gate are rows of particles; \
         the gate's particles move up.\n\n\
         **Bingham model (Eqs. 13 and 15).** Shear stress = yield stress τ0 + plastic viscosity \
         ηb x shear rate. Below τ0 a Bingham material does not flow; numerically the step is \
         smoothed (Papanastasiou, Eq. 15), so at very low shear rates the mortar is a very \
         viscous fluid (viscosity up to ηb + β τ0) that creeps rather than stands.\n\n\
         **VGM model (Eqs. 17-19 and 26).** The viscous granular material model sees the mortar \
         as grains in contact in a viscous paste. Before failure the paper replaces Eq. 16 by a \
         straight line (Eq. 19): the mortar is a very viscous fluid of viscosity τf/γ̇f. It \
         fails where the shear stress reaches the failure limit τf = σn tan(θf + φ) + Cw1 \
         (Eq. 18), which grows with the normal stress σn on the shear plane; here σn is \
         {sigma_text}, so deeper mortar is stronger. After failure (Eq. 17) shear stress = τf* \
         + ηt x shear rate, with the yield stress τf* = σn tan(θ + φ) + Cw1 and the plastic \
         viscosity ηt = η/cos θ. Both fall as shearing breaks the particle interlocking: the \
         mean contact angle θ starts at θf and decays with the shear strain the particle has \
         undergone since failure, θ = θf exp(-κ x strain) (Eq. 26, per particle).\n\n\
         **Slip at the walls (Murata, Eq. 20).** The mortar slides along the floor and the \
         walls{gate_text} against a resistance τs = τsy + ηs x slip velocity, with Table 2's \
         τsy and ηs; {slip_reading}. The runs \"without slip resistance\" (the paper's \"nss\" \
         runs) have frictionless walls. {reading_text}\n\n\
         **Time stepping.** The paper advances the particles with an explicit \
         predictor-corrector (Eqs. 21-25). With the viscosity before failure (up to 7690 Pa s \
         for No.1) an explicit step must stay below about 4e-7 s: millions of steps per second \
         of flow. rheosph instead solves the viscous forces, the wall slip and the pressure \
         implicitly in every step (scheme \"{scheme}\"; the pressure by the trapezoidal rule), \
         which allows steps about 1100 times longer; in the project's test of the coarse L-flow \
         the front stayed within 0.62 % of the explicit scheme's over 5 s.\n\n\
         **What is measured.** Flow distance: from the gate's downstream face to the farthest \
         mortar within {:.0} particle spacings of the channel floor (the paper's tape line lies \
         on the floor). Flow velocity: its rate of change over the last 0.1 s. Flow stop: the \
         paper's criterion, flow velocity below {} m/s, applied once the gate is fully open \
         ({:.2} s) and only after the front has moved at least that fast. A flow stop is the \
         criterion being met, not proof that the mortar has come to rest.\n\n",
        3.0,
        study.geometry.stop_speed_m_s,
        study.gate_open_s()
    );
}

fn geometry(md: &mut String, study: &Study) {
    let g = &study.geometry;
    let mm = |m: f64| format!("{:.0} mm", 1e3 * m);
    let volume_l = 1e3 * g.section_length_m * g.fill_height_m * g.depth_m;
    let _ = write!(
        md,
        "## Geometry and its assumptions\n\n\
         The paper shows the L-box in its Fig. 3 but gives no dimensions. It states that the \
         vertical section holds 2.5 l and how the gate moved. The box here is an assumption \
         built on those two facts:\n\n\
         | part | value | source |\n|---|---|---|\n\
         | vertical section, length along the flow | {} | assumed |\n\
         | mortar fill height | {} | assumed |\n\
         | depth across the flow | {} | assumed; with the two above {volume_l:.2} l, the paper's 2.5 l |\n\
         | wall height | {} | assumed |\n\
         | gate thickness | {} (3 particle spacings) | numerical; not in the paper |\n\
         | channel, gate to end wall | {} m | assumed, longer than the paper's flows of about 0.6 m |\n\
         | gate motion | rises at {} m/s, stops after {} m: fully open at {:.2} s | the paper's simulation (\"moved upward at a speed of 0.1 m/s, and they were stopped after they moved vertically 25 cm\"); in the experiment the door \"was lifted up quickly within 2-3 s\" |\n\
         | flow-stop speed | {} m/s | the paper |\n\n\
         The simulation is two-dimensional: a slice along the channel's centre line. The depth \
         enters only the volume; the friction of the side walls of a real box is not modelled. \
         The shape of the vertical section matters: a lower, wider fill of the same 2.5 l has \
         less head and flowed markedly less far in earlier tests (tens of per cent). Fig. 3's \
         dimensions would settle this.\n\n",
        mm(g.section_length_m),
        mm(g.fill_height_m),
        mm(g.depth_m),
        mm(g.wall_height_m),
        mm(study.gate_thickness_m()),
        g.channel_length_m,
        g.gate_speed_m_s,
        g.gate_travel_m,
        study.gate_open_s(),
        g.stop_speed_m_s
    );
}

fn resolution(md: &mut String, study: &Study, runs: &[LflowRun]) {
    let dx_mm = 1e3 * study.dx_m;
    let diffusion = sph_key(runs, "density_diffusion")
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(0.0);
    let clip_text = match sph_key(runs, "tension").as_deref() {
        Some("clip-surface") => {
            " The free-surface particles' pressure is bounded by 0, the atmosphere's (`tension = \
             \"clip-surface\"`): at the end of the paper's-resolution runs 1.7-4.4 % of the VGM \
             runs' particles are in tension (8-9 % with Eq. 11 as it is). The Bingham runs and \
             those without slip resistance keep 6-10 %: the mechanical pressure of a creeping \
             visco-plastic skin stretched along its surface, which is never below minus its \
             shear stress at a traction-free surface; at most 2.4 % of the particles of any \
             run are below minus their own shear stress (`tau`)."
        }
        _ => "",
    };
    let pressure_text = if diffusion > 0.0 {
        format!(
            "the weakly compressible pressure is noisy from particle to particle (odd-even \
             stripes) without smoothing. These runs smooth it with density diffusion (delta = \
             {diffusion}): at rest the pressure then differs from its neighbourhood's average by \
             0.5-1 % of rho g H (36-78 % without). It changes the flow distances by up to 30 %; \
             the project's reading study keeps it because it does not lower the number of the \
             paper's statements reproduced.{clip_text}"
        )
    } else {
        "the weakly compressible pressure is noisy from particle to particle. Smoothing it \
         (density diffusion, `sph.density_diffusion`) removes the stripes and changes the flow \
         distances by up to 30 %; these runs do not smooth it."
            .to_string()
    };
    let n = runs.first().map_or(0, |r| r.summary.fluid_particles);
    let layer_mm = material_key(runs, "series1_vgm", "slip_layer_m")
        .and_then(|v| v.as_f64())
        .map(|d| 1e3 * d);
    let convergence = match layer_mm {
        Some(d) => format!(
            "the slip layer of Eq. 20 has a fixed thickness here (δ = {d:.1} mm, \
             `material.slip_layer_m`), so the floor's slip resistance does not depend on the \
             spacing: with a 1.6 mm layer, a smooth gate and no tension at the free surface, \
             series 2 VGM flows 0.239 m at 3.2 mm and at 1.6 mm, and stops at 9.35 and 8.95 s \
             (the distances within 2.4-5.4 % from 4 s on). That needed the lower end of the \
             rising gate to leave the mortar behind (a wall face moving away from the fluid \
             couples no normal velocity): before, at 1.6 mm mortar rode up on it and fell ahead \
             of the front. With the slip layer read \
             as the wall distance of the particle next to the wall instead, halving the spacing \
             doubles the slip resistance and the distances do not converge with the spacing (at \
             1.6 mm the front had not left the gate by 1.65 s)."
        ),
        None => "with Eq. 20's slip layer read as the wall distance of the particle next to the \
                 wall (the reading used here), halving the spacing halves the slip layer and \
                 doubles the floor's slip resistance. At 1.6 mm the front had not left the gate \
                 by 1.65 s, where at 3.2 mm it was 4 mm past it at 1.5 s and 15 mm at 2 s: the \
                 distances of this reading do not converge with the spacing, and those of this \
                 report hold for the paper's 3.2 mm only. A slip layer of fixed thickness \
                 (`material.slip_layer_m`) does not depend on the spacing; with 1.6 mm the 3.2 mm \
                 run of series 2 VGM goes 26 % less far by 3 s."
            .to_string(),
    };
    let _ = write!(
        md,
        "## Resolution and its known effect\n\n\
         This report: particle spacing dx = {dx_mm:.1} mm, {n} particles per mortar. The \
         paper: 2376 particles, a spacing of about 3.2 mm. What the spacing does, as the \
         project measured it in earlier runs of these cases (not the runs of this report; this \
         report's own results are in Results and The paper's findings):\n\n\
         - **At the paper's 3.2 mm against half of it** (1.6 mm, four times the particles, \
         series 2 VGM): {convergence}\n\
         - **At coarse spacings** the distances are not even ordered reliably: at dx = 10 mm \
         (about 250 particles per mortar) series No.2 outruns No.3, the reverse of the paper and \
         of the 3.2 mm runs. Coarse runs check that the study works, not the distances.\n\
         - **Time step** (at 3.2 mm): the step the runs use (an acoustic Courant number of 2) \
         changes the flow distances over 5 s by at most 2.2 % (No.1), 0.6 % (No.2) and 0.2 % \
         (No.3) against half that step.\n\
         - **Pressure noise**: {pressure_text}\n",
    );
    let (d2, d3) = (
        runs.iter().find(|r| r.name == "series2_vgm"),
        runs.iter().find(|r| r.name == "series3_vgm"),
    );
    if let (Some(a), Some(b)) = (d2, d3) {
        let (a, b) = (
            a.summary.final_flow_distance_m,
            b.summary.final_flow_distance_m,
        );
        if a > b {
            let _ = writeln!(
                md,
                "- **In this report** No.2 (VGM, {a:.3} m) flows farther than No.3 ({b:.3} m): \
                 the coarse-spacing effect above, not a finding."
            );
        }
    }
    md.push('\n');
}

fn results(md: &mut String, study: &Study, runs: &[LflowRun]) {
    let _ = write!(
        md,
        "## Results\n\n\
         Flow distance and flow stop of every run. \"not reached\": the run ended (at its end \
         time) while the mortar still flowed faster than {} m/s; \"never flowed\": the front \
         never moved that fast, so the paper's stop criterion does not apply.\n\n\
         | run | mortar and model | particles | final flow distance (m) | peak flow velocity (m/s) | at the channel end | flow stop (s) | end time (s) | steps | wall time (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        study.geometry.stop_speed_m_s
    );
    let mut any_end = false;
    for r in runs {
        let s = &r.summary;
        let end = reached_end(r);
        any_end |= end;
        let (k, _) = parts(&r.name);
        let _ = writeln!(
            md,
            "| {} | {} (W/C {:.2}) | {} | {:.3} | {:.3} | {} | {} | {:.2} | {} | {:.1} |",
            r.name,
            label(&r.name),
            PRESETS.get(k.wrapping_sub(1)).map_or(f64::NAN, |p| {
                let u = p.data().unit_masses_kg_m3;
                u[0] / u[1]
            }),
            s.fluid_particles,
            s.final_flow_distance_m,
            vmax(runs, &r.name),
            if end { "**yes**" } else { "no" },
            match (s.flow_stop_time_s, s.flowed) {
                (Some(t), _) => format!("{t:.2}"),
                (None, true) => "not reached".into(),
                (None, false) => "never flowed".into(),
            },
            s.final_time_s,
            s.steps,
            s.wall_time_s
        );
    }
    if any_end {
        md.push_str(
            "\nRuns marked at the channel end reached the end wall: their final distance is the \
             box's, not the mortar's, and findings that compare them are not decided.\n",
        );
    }
    md.push('\n');
}

fn findings_table(md: &mut String, findings: &[Scored]) {
    md.push_str(
        "## The paper's findings\n\n\
         Each statement with the paper's own words (section in brackets), how it is measured \
         here, what the runs gave and the verdict. Distances are the final flow distances; the \
         thresholds (10, 15, 25, 30 %) are this report's reading of \"matters\", \"close\", \
         \"near\" and \"slightly\". A statement that holds by construction of the model, \
         whatever the runs do, is marked so and not counted as reproduced.\n\n\
         | finding | the paper says | checked here as | measured | reproduced |\n\
         |---|---|---|---|---|\n",
    );
    for f in findings {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            f.def.name,
            f.def.paper,
            f.def.measured_as,
            f.measured,
            match &f.verdict {
                Verdict::Reproduced => "yes".to_string(),
                Verdict::NotReproduced => "**no**".to_string(),
                Verdict::ByConstruction => "holds by construction (not counted)".to_string(),
                Verdict::Undecidable(why) => format!("not decidable: {why}"),
            }
        );
    }
    md.push('\n');
}

/// The first letter in upper case.
fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// A relative change in per cent, or "-".
fn pct(a: f64, b: f64) -> String {
    let c = (b - a) / a;
    if c.is_finite() {
        format!("{:+.0} %", 100.0 * c)
    } else {
        "-".into()
    }
}

/// "Why some findings are not reproduced", from this report's runs and verdicts only: the
/// statements not reproduced with what was measured, how each run ended, the measured effect
/// of the slip resistance, and the VGM runs without Fig. 12 means.
fn why(md: &mut String, study: &Study, runs: &[LflowRun], findings: &[Scored]) {
    md.push_str(
        "## Why some findings are not reproduced\n\n\
         What these runs show (every number below is from the tables above):\n\n",
    );
    let failing: Vec<&Scored> = findings
        .iter()
        .filter(|f| f.verdict == Verdict::NotReproduced)
        .collect();
    if failing.is_empty() {
        md.push_str("- **Every testable statement is reproduced or not decidable here.**\n");
    }
    for f in &failing {
        let _ = writeln!(
            md,
            "- **{}**: not reproduced; measured {}.",
            f.def.name, f.measured
        );
    }
    for f in findings {
        if let Verdict::Undecidable(why) = &f.verdict {
            let _ = writeln!(md, "- **{}**: not decidable: {why}.", f.def.name);
        }
    }
    // How each run ended.
    let stop = study.geometry.stop_speed_m_s;
    let (mut stopped, mut end_wall, mut flowing, mut creep) = (vec![], vec![], vec![], vec![]);
    for r in runs {
        let s = &r.summary;
        if reached_end(r) {
            end_wall.push(format!("{} ({:.2} s)", r.name, s.final_time_s));
        } else if let Some(t) = s.flow_stop_time_s {
            stopped.push(format!("{} at {t:.2} s", r.name));
        } else if s.flowed {
            flowing.push(r.name.clone());
        } else {
            creep.push(format!("{} ({:.3} m)", r.name, s.final_flow_distance_m));
        }
    }
    let t_end = runs
        .iter()
        .map(|r| r.summary.final_time_s)
        .fold(0.0, f64::max);
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let _ = writeln!(
        md,
        "- **How the runs ended** (the paper's mortars all stopped): stopped (flow velocity \
         below {stop} m/s) {}; reached the end wall {}; flowed but had not stopped by the end \
         time (up to {t_end:.2} s) {}; never as fast as {stop} m/s, so without a stop (final \
         distance) {}.",
        list(&stopped),
        list(&end_wall),
        list(&flowing),
        list(&creep)
    );
    // The slip resistance as measured.
    let d = |n: &str| {
        runs.iter()
            .find(|r| r.name == n)
            .map_or(f64::NAN, |r| r.summary.final_flow_distance_m)
    };
    let slip: Vec<String> = (1..=3)
        .map(|k| {
            format!(
                "No.{k} {}",
                pct(
                    d(&format!("series{k}_vgm")),
                    d(&format!("series{k}_vgm_noslip"))
                )
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "- **The slip resistance, as measured**: removing it (frictionless walls) changes the \
         VGM final distances by {} (the paper: it matters for No.1 and No.2, not for No.3).",
        slip.join(", ")
    );
    // VGM runs without Fig. 12 means.
    let no_means: Vec<&str> = runs
        .iter()
        .filter(|r| r.name.ends_with("_vgm") && !r.series.iter().any(|s| s[3].is_finite()))
        .map(|r| r.name.as_str())
        .collect();
    if !no_means.is_empty() {
        let _ = writeln!(
            md,
            "- **No Fig. 12 means**: in {} no failed particle moved faster than {stop} m/s at any \
             output (the mortar did not fail, or flowed only on Eq. 19's line before failure), \
             so the τf* and ηt statements have nothing to read there.",
            no_means.join(", ")
        );
    }
    let reach: Vec<String> = (1..=3)
        .map(|k| format!("{:.1} %", 100.0 * eta_t_reach(k)))
        .collect();
    let _ = writeln!(
        md,
        "- **ηt can hardly change** (a property of Eq. 17, not a result): ηt = η/cos θ lies \
         between η and η/cos θf, {} apart for No.1, No.2 and No.3 (Table 2's θf).\n",
        reach.join(", ")
    );
}

fn files(md: &mut String) {
    md.push_str(
        "## The files in this folder\n\n\
         - `report.md`: this report; the PNG figures beside it.\n\
         - `runs/NAME/` for each of the nine runs: `timeseries.csv` (one row per output time: \
         time, flow distance, flow velocity, the Fig. 12 means and energies; empty or NaN means \
         where no failed particle moves), `summary.json` (the case as run, counts, the final \
         row, the flow-stop time), `particles.pvd` with `particles/*.vtu` (every particle at \
         every output: velocity, pressure, τf*, ηt, θ, failed, ...; open the `.pvd` file in \
         ParaView) and `walls.pvd` with `walls/*.vtu` (the box and the gate).\n",
    );
}
