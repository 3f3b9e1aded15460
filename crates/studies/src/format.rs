//! Numbers as the program prints them (the files keep every digit).

/// `x` rounded to `sig` significant digits, written without trailing zeros: 2.4999999999 ->
/// "2.5", 10.0 -> "10", 0.0112934 -> "0.0113", 1.23456e-5 -> "1.23e-5". For what the program
/// prints (the files keep every digit).
pub fn num(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    let mag = x.abs().log10().floor() as i32;
    if !(-3..=4).contains(&mag) {
        let s = format!("{:.*e}", sig - 1, x);
        return match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        };
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    let unit = 10f64.powi(mag + 1 - sig as i32);
    let x = if unit > 1.0 {
        (x / unit).round() * unit
    } else {
        x
    };
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The metres of a length as `rheosph run` prints it: below a micrometre as 0.
pub fn metres(x: f64) -> String {
    if x.abs() < 1e-6 {
        "0".into()
    } else {
        num(x, 3)
    }
}
