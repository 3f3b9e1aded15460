//! The nine shipped L-flow cases of the paper (`cases/lflow/`), embedded in the binary.

/// The nine cases: (name, TOML text).
pub const CASES: [(&str, &str); 9] = [
    (
        "series1_vgm",
        include_str!("../../../../cases/lflow/series1_vgm.toml"),
    ),
    (
        "series2_vgm",
        include_str!("../../../../cases/lflow/series2_vgm.toml"),
    ),
    (
        "series3_vgm",
        include_str!("../../../../cases/lflow/series3_vgm.toml"),
    ),
    (
        "series1_bingham",
        include_str!("../../../../cases/lflow/series1_bingham.toml"),
    ),
    (
        "series2_bingham",
        include_str!("../../../../cases/lflow/series2_bingham.toml"),
    ),
    (
        "series3_bingham",
        include_str!("../../../../cases/lflow/series3_bingham.toml"),
    ),
    (
        "series1_vgm_noslip",
        include_str!("../../../../cases/lflow/series1_vgm_noslip.toml"),
    ),
    (
        "series2_vgm_noslip",
        include_str!("../../../../cases/lflow/series2_vgm_noslip.toml"),
    ),
    (
        "series3_vgm_noslip",
        include_str!("../../../../cases/lflow/series3_vgm_noslip.toml"),
    ),
];
