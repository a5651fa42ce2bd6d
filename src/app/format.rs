//! Numbers for people: the one formatter behind every title, legend, readout, table cell and
//! exported caption of the views (CSV files keep full precision, see
//! [`csv_num`](crate::app::views::csv_num)).
//!
//! A value is rounded to a number of significant digits (4 by default) with trailing zeros
//! dropped; from 10⁴ up and below 10⁻³ it is written in scientific notation with a Unicode
//! exponent (`1.235×10⁻⁵`), and negative numbers use the minus sign (U+2212). The decision
//! is made after rounding, so 9 999.7 becomes `1×10⁴`, not `10000`.

/// The default number of significant digits.
pub const DIGITS: usize = 4;

/// `v` to [`DIGITS`] significant digits (see the module documentation).
pub fn num(v: f64) -> String {
    num_digits(v, DIGITS)
}

/// `v` to `digits` (1–17) significant digits, trailing zeros dropped, scientific notation
/// outside [10⁻³, 10⁴); `∞`, `−∞` and `—` (not a number) for the non-finite values.
pub fn num_digits(v: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if v.is_nan() {
        return "—".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    // Round once, in scientific form, and read the exponent of the rounded value.
    let sci = format!("{:.*e}", digits - 1, v.abs());
    let (mantissa, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let sign = if v < 0.0 { "−" } else { "" };
    if (-3..4).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        let fixed = format!("{:.*}", decimals, v.abs());
        format!("{sign}{}", trim_zeros(&fixed))
    } else {
        format!("{sign}{}×10{}", trim_zeros(mantissa), superscript(exp))
    }
}

/// Significant digits a number field shows when its exact text would be longer.
pub const FIELD_DIGITS: usize = 6;

/// The text of a design-panel number field, in a form one can type back (ASCII `-`, `e`
/// exponent outside 1e-3 ≤ |v| < 1e6): the exact shortest text when it has at most 7
/// significant digits (`1e-12`, `0.0775`, `-1.5`), else [`FIELD_DIGITS`] digits
/// (`1.27271` for a computed 1.2727077071311467). [`parse_field`] gives the exact value
/// back for the shown text, so clicking into a field and out again changes nothing.
pub fn field_text(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimal = (1e-3..1e6).contains(&v.abs());
    let exact = if decimal {
        format!("{v}")
    } else {
        format!("{v:e}")
    };
    let mantissa = exact.split('e').next().unwrap_or("");
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    if digits.trim_start_matches('0').len() <= 7 {
        return exact;
    }
    if decimal {
        let exp = v.abs().log10().floor() as i32;
        let decimals = (FIELD_DIGITS as i32 - 1 - exp).max(0) as usize;
        trim_zeros(&format!("{v:.decimals$}")).to_string()
    } else {
        let sci = format!("{v:.*e}", FIELD_DIGITS - 1);
        match sci.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
            None => sci,
        }
    }
}

/// Parses a number field's text: `current` itself when the text is the one
/// [`field_text`] shows for it (nothing was typed), else the typed number (spaces ignored,
/// `−` read as `-`, `1e-12` accepted); `None` when it is not a number.
pub fn parse_field(text: &str, current: f64) -> Option<f64> {
    if text.trim() == field_text(current) {
        return Some(current);
    }
    let t: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| if c == '−' { '-' } else { c })
        .collect();
    t.parse().ok()
}

/// A signed quantity with a unit, `num(v) unit` (no space before `°`).
pub fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        num(v)
    } else if unit == "°" {
        format!("{}°", num(v))
    } else {
        format!("{} {unit}", num(v))
    }
}

/// Drops trailing zeros (and a trailing point) after a decimal point.
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// An integer in Unicode superscript digits (`−5` → `⁻⁵`).
pub fn superscript(k: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        if let Some(d) = c.to_digit(10) {
            s.push(DIGITS[d as usize]);
        }
    }
    s
}

/// A complex number `a ± jb` for readouts.
pub fn complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        num(re)
    } else {
        let op = if im < 0.0 { "−" } else { "+" };
        format!("{} {op} j{}", num(re), num(im.abs()))
    }
}

/// How a model's output or input name is shown (`alpha` → `α`, `q_cockpit` → `q′`).
pub fn signal_name(name: &str) -> String {
    match name {
        "alpha" => "α".into(),
        "q_cockpit" => "q′".into(),
        "theta" => "θ".into(),
        "delta" => "δ".into(),
        "elevator" | "delta_e" => "δE".into(),
        "canard" | "delta_c" => "δC".into(),
        other => other.replace("alpha", "α").replace("theta", "θ"),
    }
}

/// A line of plain report text as the Tables view shows it: signal and Greek names spelt in
/// ASCII as their symbols (`alpha/elevator` → `α/δE`, `tau_max` → `τ_max`) and the ASCII
/// hyphen-minus of a negative number or a difference as the minus sign (`-0.034` → `−0.034`,
/// `s - 0.02` → `s − 0.02`). Hyphens inside words stay.
pub fn pretty_text(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(line.len() + 8);
    let mut word = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_alphanumeric() || c == '_' {
            word.push(c);
            continue;
        }
        let after_word = !word.is_empty();
        out.push_str(&pretty_word(&word));
        word.clear();
        let next = chars.get(i + 1).copied();
        let before = if i > 0 {
            chars.get(i - 1).copied()
        } else {
            None
        };
        let minus = c == '-'
            && !after_word
            && (next.is_some_and(|n| n.is_ascii_digit() || n == '.' || n == ' ')
                && before.is_none_or(|b| !b.is_alphanumeric()));
        out.push(if minus { '−' } else { c });
    }
    out.push_str(&pretty_word(&word));
    out
}

/// One word of [`pretty_text`].
fn pretty_word(w: &str) -> String {
    const GREEK: [(&str, &str); 9] = [
        ("alpha", "α"),
        ("tau", "τ"),
        ("omega", "ω"),
        ("sigma", "σ"),
        ("zeta", "ζ"),
        ("rho", "ρ"),
        ("psi", "ψ"),
        ("theta", "θ"),
        ("delta", "δ"),
    ];
    match w {
        "alpha" | "q_cockpit" | "theta" | "delta" | "elevator" | "canard" | "delta_e"
        | "delta_c" => return signal_name(w),
        _ => {}
    }
    let (head, tail) = w.split_once('_').map_or((w, None), |(h, t)| (h, Some(t)));
    match GREEK.iter().find(|(name, _)| *name == head) {
        Some((_, g)) => match tail {
            Some(t) => format!("{g}_{t}"),
            None => (*g).to_string(),
        },
        None => w.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Field texts give the exact value back (shown text → current value; typed text →
    /// itself), are short, and typed scientific notation is read exactly.
    #[test]
    fn field_text_and_parse_field_lose_nothing() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..20_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let mant = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let exp = ((seed % 40) as i32) - 20;
            let v = mant * 10f64.powi(exp);
            let t = field_text(v);
            assert_eq!(parse_field(&t, v), Some(v), "{v:e} shown as {t}");
            assert!(t.len() <= 13, "{v:e} shown as {t}");
            let typed = format!("{v:e}");
            assert_eq!(parse_field(&typed, 1.0), Some(v));
        }
        for (v, t) in [
            (1e-12, "1e-12"),
            (0.05, "0.05"),
            (-1.5, "-1.5"),
            (70.0, "70"),
            (1e9, "1e9"),
            (0.0, "0"),
            (0.0775, "0.0775"),
            (1.2727077071311467, "1.27271"),
            (0.6992068795869155, "0.699207"),
            (1.2345678901e-4, "1.23457e-4"),
        ] {
            assert_eq!(field_text(v), t);
        }
        assert_eq!(parse_field("−2.5", 0.0), Some(-2.5));
        assert_eq!(parse_field(" 1 000 ", 0.0), Some(1000.0));
        assert_eq!(parse_field("abc", 0.0), None);
    }

    #[test]
    fn report_text_gets_symbols_and_minus_signs() {
        assert_eq!(
            pretty_text("      alpha/elevator = -0.034021 (s - 0.019416 ± j4.8903)"),
            "      α/δE = −0.034021 (s − 0.019416 ± j4.8903)"
        );
        assert_eq!(
            pretty_text("transmission zeros [alpha, q] = -15.875, 20.089"),
            "transmission zeros [α, q] = −15.875, 20.089"
        );
        assert_eq!(
            pretty_text("tau_max = 0.5 s, q_cockpit"),
            "τ_max = 0.5 s, q′"
        );
        assert_eq!(
            pretty_text("loop-at-a-time, 1e-5, x-1"),
            "loop-at-a-time, 1e-5, x-1"
        );
        assert_eq!(pretty_text("alphabet taupe"), "alphabet taupe");
    }

    #[test]
    fn significant_digits_and_notation() {
        // (value, expected): hand-written, the rule of the module documentation.
        let cases: &[(f64, &str)] = &[
            (0.01904761904761905, "0.01905"),
            (0.05, "0.05"),
            (-1.5, "−1.5"),
            (70.0, "70"),
            (1000.0, "1000"),
            (9999.7, "1×10⁴"),
            (12345.678, "1.235×10⁴"),
            (99999.7, "1×10⁵"),
            (123456.0, "1.235×10⁵"),
            (0.001, "0.001"),
            (0.00099996, "0.001"),
            (0.000123456, "1.235×10⁻⁴"),
            (1e-300, "1×10⁻³⁰⁰"),
            (1.0e300 / 3.0, "3.333×10²⁹⁹"),
            (0.27143, "0.2714"),
            (6.0867, "6.087"),
            (0.0, "0"),
            (f64::INFINITY, "∞"),
            (f64::NEG_INFINITY, "−∞"),
            (f64::NAN, "—"),
        ];
        for (v, want) in cases {
            assert_eq!(num(*v), *want, "num({v:e})");
        }
        assert_eq!(num_digits(0.01904761904761905, 2), "0.019");
        assert_eq!(num_digits(2.0f64.sqrt(), 5), "1.4142");
    }

    #[test]
    fn never_longer_than_the_digits_allow() {
        // Property: whatever the magnitude, at most DIGITS digits reach the screen
        // (plus sign, point and exponent).
        let mut v = 1.234_567_890_123e-320_f64.max(f64::MIN_POSITIVE);
        while v < 1e300 {
            for x in [v, -v, v * 7.77] {
                let s = num(x);
                let mantissa = s.split('×').next().unwrap_or(&s);
                let digits = mantissa.chars().filter(char::is_ascii_digit).count();
                let leading = mantissa
                    .trim_start_matches('−')
                    .chars()
                    .take_while(|c| *c == '0' || *c == '.')
                    .filter(char::is_ascii_digit)
                    .count();
                assert!(digits - leading <= DIGITS, "{x:e} → {s}");
                assert!(s.chars().count() <= 14, "{x:e} → {s}");
            }
            v *= 3.1;
        }
    }

    #[test]
    fn complex_and_names() {
        assert_eq!(complex(-0.7039, 1.1082), "−0.7039 + j1.108");
        assert_eq!(complex(-0.7039, -1.1082), "−0.7039 − j1.108");
        assert_eq!(complex(2.0, 0.0), "2");
        assert_eq!(signal_name("q_cockpit"), "q′");
        assert_eq!(signal_name("alpha"), "α");
        assert_eq!(superscript(-12), "⁻¹²");
    }
}
