//! The paper's statements on the L-flow (Cao & Li 2017, Sections 4.1, 4.2 and 5), defined once:
//! what each says, how it is measured on the nine runs and its verdict. The `rheosph lflow`
//! report, the reading study (docs/lflow-reading-study.md) and the README all count with
//! [`score`] and [`Count`]. A statement that holds whatever the runs do ([`STATEMENTS`]'s
//! `by_construction`) gets [`Verdict::ByConstruction`] and is not counted as reproduced.

use crate::lflow::run_result::RunResult;
use rheosph_engine::model::rheology::Preset;
use std::collections::BTreeMap;

/// The nine cases' names, in the report's order.
const VGM: [&str; 3] = ["series1_vgm", "series2_vgm", "series3_vgm"];

/// A statement of the paper and how it is measured.
#[derive(Clone, Copy, Debug)]
pub struct Definition {
    /// Short key (the reading study's table column).
    pub key: &'static str,
    /// What it says, in a few words.
    pub name: &'static str,
    /// The paper's words, with their section (the bracketed readings correct its typos).
    pub paper: &'static str,
    /// How it is measured here.
    pub measured_as: &'static str,
    /// It holds whatever the runs do (it is labelled so and not counted).
    pub by_construction: bool,
}

/// The verdict on one statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Reproduced.
    Reproduced,
    /// Not reproduced.
    NotReproduced,
    /// Holds by construction of the model, whatever the runs do: not counted.
    ByConstruction,
    /// Cannot be decided from these runs, and why.
    Undecidable(String),
}

/// One statement scored on the runs.
#[derive(Clone, Debug)]
pub struct Scored {
    /// Its definition.
    pub def: &'static Definition,
    /// What was measured.
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
}

const ORDER: &str = "\"The final flow distance of series No. 1 mortar was shortest\"; \"the final \
    flow distances of series No. 2 and No. 3 were near (about 6 cm [read: 60 cm])\" (4.1, \
    experiment); \"Like the experimental results, the final flow distances increase with the \
    decrease [read: increase] of W/C\" (4.2)";

/// The statements, in the order they are reported: 13, of which one holds by construction.
pub const STATEMENTS: [Definition; 13] = [
    Definition {
        key: "all stop",
        name: "All nine flows stop in the channel",
        paper: "\"the final flow distances of series No. 2 and No. 3 were near\" (4.1): every \
                mortar has a final flow distance, its flow stops (the paper's criterion: flow \
                velocity below 0.015 m/s)",
        measured_as: "a flow stop time in all nine runs, each front short of the end wall (2 dx)",
        by_construction: false,
    },
    Definition {
        key: "1<2~3",
        name: "Final distance No.1 < No.2 ≈ No.3 (VGM)",
        paper: ORDER,
        measured_as: "VGM distances d1 < d2, d1 < d3 and abs(d2 - d3) / max(d2, d3) <= 25 %",
        by_construction: false,
    },
    Definition {
        key: "No.1>=5cm",
        name: "No.1 flows out (VGM)",
        paper: "\"The final flow distance of series No. 1 mortar was shortest\" (4.1): shortest, \
                but a flow",
        measured_as: "VGM No.1 final distance at least 0.05 m",
        by_construction: false,
    },
    Definition {
        key: "V>B 1",
        name: "No.1: VGM slightly farther than Bingham",
        paper: "\"In case of series No. 1 and No. 2, the final flow distance of VGM model is \
                slightly larger than that of Bingham model\" (4.2, Fig. 7)",
        measured_as: "1 < d_VGM / d_Bingham <= 1.30",
        by_construction: false,
    },
    Definition {
        key: "V>B 2",
        name: "No.2: VGM slightly farther than Bingham",
        paper: "\"In case of series No. 1 and No. 2, the final flow distance of VGM model is \
                slightly larger than that of Bingham model\" (4.2, Fig. 7)",
        measured_as: "1 < d_VGM / d_Bingham <= 1.30",
        by_construction: false,
    },
    Definition {
        key: "V~B 3",
        name: "No.3: VGM about equal to Bingham",
        paper: "\"in case of series No. 3, the numerical results using either of the VGM and \
                Bingham models are very close to the experimental results\" (4.2); \"Using the \
                VGM model and the Bingham model got close numerical results\" (5)",
        measured_as: "abs(d_VGM / d_Bingham - 1) <= 15 %",
        by_construction: false,
    },
    Definition {
        key: "slip 1",
        name: "No.1: ignoring the slip resistance matters",
        paper: "\"for series No. 1 and No. 2, the numerical results were not well consistent \
                with the experimental results when the slippage resistance was not taken into \
                account\" (4.2, Fig. 8)",
        measured_as: "the final distance without slip resistance (frictionless walls) more than \
                      10 % from the VGM one",
        by_construction: false,
    },
    Definition {
        key: "slip 2",
        name: "No.2: ignoring the slip resistance matters",
        paper: "\"for series No. 1 and No. 2, the numerical results were not well consistent \
                with the experimental results when the slippage resistance was not taken into \
                account\" (4.2, Fig. 8)",
        measured_as: "the final distance without slip resistance (frictionless walls) more than \
                      10 % from the VGM one",
        by_construction: false,
    },
    Definition {
        key: "slip 3",
        name: "No.3: ignoring the slip resistance does not matter",
        paper: "\"The numerical results of series No. 3, using the VGM model but ignoring the \
                slippage resistance, were close to experimental results\" (4.2, Fig. 8)",
        measured_as: "the final distance without slip resistance within 10 % of the VGM one",
        by_construction: false,
    },
    Definition {
        key: "tf* low",
        name: "τf* larger lower down (VGM, all three)",
        paper: "\"For the same sample and flow moment, the τf* at lower location is larger. This \
                is because the σn is larger at the lower location\" (4.2, Fig. 10)",
        measured_as: "at the first output at or after 1 s, the mean τf* of the failed particles \
                      moving faster than 0.015 m/s in the lower half (by height, split at their \
                      median) above that of the upper half, in all three VGM runs (shown: the \
                      difference, No.1/2/3)",
        by_construction: false,
    },
    Definition {
        key: "tf* falls",
        name: "Mean τf* falls with time (VGM, all three)",
        paper: "\"The average τf* decreases with the flow time and finally approaches to a \
                certain value\" (4.2, Fig. 12)",
        measured_as: "the mean of `mean_tau_f_star_Pa` over the last third of its outputs below \
                      that over the first third, in all three VGM runs (shown: the change, \
                      No.1/2/3)",
        by_construction: false,
    },
    Definition {
        key: "eta_t 1",
        name: "No.1: mean ηt falls with time",
        paper: "\"The average ηt of series No.1 decreases with the flow time\" (4.2, Fig. 12)",
        measured_as: "the mean of `mean_eta_t_Pa_s` over the last third of its outputs more than \
                      1 % below that over the first third (ηt = η/cos θ can fall at most 1 - \
                      cos θf = 4.0 % for No.1)",
        by_construction: false,
    },
    Definition {
        key: "eta_t 2-3",
        name: "No.2 and No.3: mean ηt nearly constant",
        paper: "\"the average ηt of any of series No.2 and No.3 nearly don't change\" (4.2, \
                Fig. 12)",
        measured_as: "holds by construction: ηt = η/cos θ with θ between 0 and θf changes by at \
                      most 1 - cos θf (0.7 % for No.2, 0.2 % for No.3), whatever the flow; \
                      shown: the change over the same thirds",
        by_construction: true,
    },
];

/// Mean of the finite values of a column over the first and the last third of its finite
/// samples (NaN for fewer than 3).
pub fn first_last_third(v: &[f64]) -> (f64, f64) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.len() < 3 {
        return (f64::NAN, f64::NAN);
    }
    let k = f.len() / 3;
    let m = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    (m(&f[..k]), m(&f[f.len() - k..]))
}

/// The largest relative change of ηt = η/cos θ of series `k` (1-3): 1 - cos θf.
pub fn eta_t_reach(k: usize) -> f64 {
    let p = [Preset::Series1, Preset::Series2, Preset::Series3];
    1.0 - p[k - 1].data().theta_f_rad.cos()
}

/// The statements scored on the nine runs (a run missing, or failed, leaves the statements
/// that read it undecidable).
pub fn score(runs: &BTreeMap<String, RunResult>) -> Vec<Scored> {
    let ok = |n: &str| runs.get(n).filter(|r| r.error.is_none());
    let d = |n: &str| ok(n).map_or(f64::NAN, |r| r.distance_m);
    let need = |names: &[&str]| -> Result<(), String> {
        match names.iter().find(|n| ok(n).is_none()) {
            Some(n) => Err(match runs.get(*n) {
                Some(_) => format!("{n} failed"),
                None => format!("{n} was not run"),
            }),
            None => Ok(()),
        }
    };
    let judge = |r: Result<bool, String>| match r {
        Ok(true) => Verdict::Reproduced,
        Ok(false) => Verdict::NotReproduced,
        Err(why) => Verdict::Undecidable(why),
    };
    let mut out = Vec::new();
    let mut push = |k: usize, measured: String, verdict: Verdict| {
        out.push(Scored {
            def: &STATEMENTS[k],
            measured,
            verdict,
        });
    };
    let all: Vec<&str> = crate::lflow::cases::CASES.iter().map(|c| c.0).collect();
    // All stop.
    let not_stopped: Vec<String> = all
        .iter()
        .filter(|n| !ok(n).is_some_and(|r| r.stop_s.is_some() && !r.reached_end))
        .map(|n| short(n))
        .collect();
    push(
        0,
        if not_stopped.is_empty() {
            "9 of 9 stop".into()
        } else {
            format!("not stopped: {}", not_stopped.join(", "))
        },
        judge(need(&all).map(|()| not_stopped.is_empty())),
    );
    let (d1, d2, d3) = (d(VGM[0]), d(VGM[1]), d(VGM[2]));
    let near = (d2 - d3).abs() / d3.max(d2);
    push(
        1,
        format!(
            "{d1:.3} / {d2:.3} / {d3:.3} m; No.2 and No.3 {:.0} % apart",
            100.0 * near
        ),
        judge(need(&VGM).map(|()| d1 < d2 && d1 < d3 && near <= 0.25)),
    );
    push(
        2,
        format!("{d1:.3} m"),
        judge(need(&VGM[..1]).map(|()| d1 >= 0.05)),
    );
    for k in 1..=3 {
        let (nv, nb) = (format!("series{k}_vgm"), format!("series{k}_bingham"));
        let (v, b) = (d(&nv), d(&nb));
        let r = v / b;
        push(
            2 + k,
            format!(
                "VGM {v:.3} m, Bingham {b:.3} m ({:+.0} %)",
                100.0 * (r - 1.0)
            ),
            judge(need(&[&nv, &nb]).map(|()| {
                if k < 3 {
                    r > 1.0 && r <= 1.30
                } else {
                    (r - 1.0).abs() <= 0.15
                }
            })),
        );
    }
    for k in 1..=3 {
        let (nv, nn) = (format!("series{k}_vgm"), format!("series{k}_vgm_noslip"));
        let (v, n) = (d(&nv), d(&nn));
        let ch = (n - v) / v;
        let end = if ok(&nn).is_some_and(|r| r.reached_end) {
            " (without: at the end wall)"
        } else {
            ""
        };
        push(
            5 + k,
            format!(
                "with {v:.3} m, without {n:.3} m ({:+.0} %){end}",
                100.0 * ch
            ),
            judge(need(&[&nv, &nn]).and_then(|()| {
                if v > 0.0 {
                    Ok(if k == 3 {
                        ch.abs() < 0.10
                    } else {
                        ch.abs() > 0.10
                    })
                } else {
                    Err(format!("{nv} did not pass the gate (0 m)"))
                }
            })),
        );
    }
    // tau_f* lower down and falling, eta_t.
    let mut lows = Vec::new();
    let mut falls = Vec::new();
    let (mut low_ok, mut fall_ok) = (true, true);
    for n in VGM {
        let r = ok(n);
        let (lo, hi) = r.map_or((f64::NAN, f64::NAN), |r| r.tau_low_high_pa);
        low_ok &= lo.is_finite() && lo > hi;
        lows.push(if lo.is_finite() {
            format!("{:+.0}", lo - hi)
        } else {
            "-".into()
        });
        let col: Vec<f64> = r.map_or(Vec::new(), |r| r.means.iter().map(|m| m[1]).collect());
        let (a, b) = first_last_third(&col);
        fall_ok &= a.is_finite() && b < a;
        falls.push(if a.is_finite() {
            format!("{:+.0}", 100.0 * (b / a - 1.0))
        } else {
            "-".into()
        });
    }
    push(
        9,
        format!("{} Pa", lows.join(" / ")),
        judge(need(&VGM).map(|()| low_ok)),
    );
    push(
        10,
        format!("{} %", falls.join(" / ")),
        judge(need(&VGM).map(|()| fall_ok)),
    );
    let eta_change = |n: &str| {
        let col: Vec<f64> = ok(n).map_or(Vec::new(), |r| r.means.iter().map(|m| m[2]).collect());
        let (a, b) = first_last_third(&col);
        b / a - 1.0
    };
    let pc = |c: f64| {
        if c.is_finite() {
            format!("{:+.1} %", 100.0 * c)
        } else {
            "- (no means)".into()
        }
    };
    let e1 = eta_change(VGM[0]);
    push(
        11,
        pc(e1),
        judge(need(&VGM[..1]).map(|()| e1.is_finite() && e1 < -0.01)),
    );
    let (e2, e3) = (eta_change(VGM[1]), eta_change(VGM[2]));
    push(
        12,
        format!("{} / {}", pc(e2), pc(e3)),
        match need(&VGM[1..]) {
            Err(why) => Verdict::Undecidable(why),
            Ok(()) => Verdict::ByConstruction,
        },
    );
    out
}

/// A case name in a few characters: 2V, 1B, 3Vn.
fn short(n: &str) -> String {
    n.replace("series", "")
        .replace("_vgm", "V")
        .replace("_bingham", "B")
        .replace("_noslip", "n")
}

/// The count of the verdicts: the one count the report, the README and the docs quote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Count {
    /// Reproduced.
    pub reproduced: usize,
    /// Not reproduced.
    pub not_reproduced: usize,
    /// Not decidable from the runs.
    pub undecidable: usize,
    /// Holding by construction (not counted).
    pub by_construction: usize,
}

impl Count {
    /// The count of scored statements.
    pub fn of(scored: &[Scored]) -> Self {
        let n = |f: fn(&Verdict) -> bool| scored.iter().filter(|s| f(&s.verdict)).count();
        let by_construction = scored.iter().filter(|s| s.def.by_construction).count();
        Count {
            reproduced: n(|v| *v == Verdict::Reproduced),
            not_reproduced: n(|v| *v == Verdict::NotReproduced),
            undecidable: scored.len()
                - by_construction
                - n(|v| *v == Verdict::Reproduced)
                - n(|v| *v == Verdict::NotReproduced),
            by_construction,
        }
    }

    /// The statements the runs can test: all but those holding by construction.
    pub fn testable(&self) -> usize {
        self.reproduced + self.not_reproduced + self.undecidable
    }

    /// "6 of the paper's 12 testable statements reproduced, 5 not, 1 not decidable; 1 more
    /// holds by construction and is not counted".
    pub fn sentence(&self) -> String {
        let mut s = format!(
            "{} of the paper's {} testable statements reproduced, {} not",
            self.reproduced,
            self.testable(),
            self.not_reproduced
        );
        if self.undecidable > 0 {
            s.push_str(&format!(", {} not decidable", self.undecidable));
        }
        if self.by_construction > 0 {
            s.push_str(&format!(
                "; {} more {} by construction and {} not counted",
                self.by_construction,
                if self.by_construction == 1 {
                    "holds"
                } else {
                    "hold"
                },
                if self.by_construction == 1 {
                    "is"
                } else {
                    "are"
                }
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, d: f64, stop: Option<f64>) -> (String, RunResult) {
        (
            name.to_string(),
            RunResult {
                name: name.into(),
                distance_m: d,
                stop_s: stop,
                flowed: true,
                means: (0..9)
                    .map(|k| [k as f64, 500.0 - k as f64, 450.0 - 0.1 * k as f64])
                    .collect(),
                tau_low_high_pa: (300.0, 200.0),
                ..Default::default()
            },
        )
    }

    /// The paper's 3.2 mm distances and stops as docs/lflow-reading-study.md records them
    /// (rounded there; No.1 Bingham a little short of No.1 VGM, as its "+0 %" pass says): the
    /// distance statements as recorded; ηt of No.2-3 holds by construction and is not counted;
    /// a missing run leaves its statements undecidable, not failed.
    #[test]
    fn statements_score_the_recorded_distances() {
        let mut runs: BTreeMap<String, RunResult> = [
            run("series1_vgm", 0.0914, None),
            run("series2_vgm", 0.239, Some(9.35)),
            run("series3_vgm", 0.466, None),
            run("series1_bingham", 0.0912, None),
            run("series2_bingham", 0.186, Some(7.4)),
            run("series3_bingham", 0.462, None),
            run("series1_vgm_noslip", 0.130, Some(9.15)),
            run("series2_vgm_noslip", 0.771, None),
            run("series3_vgm_noslip", 0.897, None),
        ]
        .into_iter()
        .collect();
        let v = |s: &[Scored], key: &str| {
            s.iter()
                .find(|x| x.def.key == key)
                .map(|x| x.verdict.clone())
                .expect("key")
        };
        let s = score(&runs);
        assert_eq!(s.len(), STATEMENTS.len());
        for (key, want) in [
            ("all stop", Verdict::NotReproduced),
            ("1<2~3", Verdict::NotReproduced),
            ("No.1>=5cm", Verdict::Reproduced),
            ("V>B 1", Verdict::Reproduced),
            ("V>B 2", Verdict::Reproduced),
            ("V~B 3", Verdict::Reproduced),
            ("slip 1", Verdict::Reproduced),
            ("slip 2", Verdict::Reproduced),
            ("slip 3", Verdict::NotReproduced),
            ("eta_t 2-3", Verdict::ByConstruction),
        ] {
            assert_eq!(v(&s, key), want, "{key}");
        }
        let c = Count::of(&s);
        assert_eq!((c.testable(), c.by_construction), (12, 1));
        assert!(
            c.sentence()
                .ends_with("; 1 more holds by construction and is not counted"),
            "{}",
            c.sentence()
        );
        runs.remove("series3_bingham");
        let s = score(&runs);
        assert!(matches!(v(&s, "V~B 3"), Verdict::Undecidable(w) if w.contains("not run")));
        assert_eq!(Count::of(&s).testable(), 12);
    }

    /// The README and the docs quote the count of [`STATEMENTS`]: 12 testable, 1 by
    /// construction.
    #[test]
    fn readme_and_docs_quote_this_count() {
        let testable = STATEMENTS.iter().filter(|d| !d.by_construction).count();
        let by_construction = STATEMENTS.len() - testable;
        assert_eq!((testable, by_construction), (12, 1));
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for (file, want) in [
            (
                "README.md",
                format!(
                    "of the paper's {testable} testable statements (a 13th holds by construction"
                ),
            ),
            (
                "docs/validation.md",
                format!("of the {testable} testable statements (a 13th holds by construction"),
            ),
            (
                "docs/lflow-reading-study.md",
                format!("The statements ({testable} testable, {by_construction} by construction)"),
            ),
        ] {
            let text = std::fs::read_to_string(root.join(file)).expect(file);
            assert!(text.contains(&want), "{file} does not say {want:?}");
        }
    }

    /// ηt = η/cos θ: at most 4.0, 0.7 and 0.2 % of change (Table 2's θf).
    #[test]
    fn eta_t_reach_is_table_2s() {
        let r: Vec<f64> = (1..=3).map(|k| (1000.0 * eta_t_reach(k)).round()).collect();
        assert_eq!(r, vec![40.0, 7.0, 2.0]);
    }
}
