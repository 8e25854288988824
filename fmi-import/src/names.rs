//! Names that a user typed, against the names there are.

/// Best match for a misspelled `name` among `candidates`, as `" (did you mean `x`?)"`.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let lower = name.to_lowercase();
    let best = candidates
        .into_iter()
        .map(|c| {
            let distance = if c.to_lowercase() == lower {
                0
            } else {
                strsim::damerau_levenshtein(name, c)
            };
            (distance, c)
        })
        .min();
    match best {
        Some((distance, candidate)) if distance <= (name.chars().count() / 3).max(2) => {
            format!(" (did you mean `{candidate}`?)")
        }
        _ => String::new(),
    }
}
