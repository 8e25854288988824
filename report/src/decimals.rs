//! Fixed-decimal numbers, shared by the tables and the figures.

/// `v` with `d` decimals, without a minus sign on zero (table values and the
/// figures' tick labels).
pub(crate) fn fixed(v: f64, d: usize) -> String {
    let text = format!("{v:.d$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}
