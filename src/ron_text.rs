//! The station's text files (RON): their errors by line and column, and numbers that must
//! be finite. Numbers in the station's text files must be finite: RON reads `NaN`, `inf` and a literal
//! too large for an f64 (`1e999`) as numbers, and one of them in a rotation, a radio or a
//! stride blanks the map or stalls a loop that steps through time. This finds the first, by
//! line and column, before the file is used.

/// Where the first number that is not finite stands: (line, column, the text), 1-based.
#[must_use]
pub fn first_non_finite(text: &str) -> Option<(usize, usize, String)> {
    let b = text.as_bytes();
    let (mut i, mut line, mut line_start) = (0, 1, 0);
    while i < b.len() {
        let c = b[i];
        match c {
            b'\n' => {
                line += 1;
                line_start = i + 1;
                i += 1;
            }
            b'"' => {
                // A string: skip to its end (escapes included).
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    } else if b[i] == b'\n' {
                        line += 1;
                        line_start = i + 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    if b[i] == b'\n' {
                        line += 1;
                        line_start = i + 1;
                    }
                    i += 1;
                }
                i += 2;
            }
            _ if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-' || c == b'+' => {
                let start = i;
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'_' | b'.' | b'-' | b'+'))
                {
                    i += 1;
                }
                let token = &text[start..i];
                let bare = token.trim_start_matches(['-', '+']);
                let number = bare.starts_with(|c: char| c.is_ascii_digit() || c == '.');
                let bad = matches!(bare, "NaN" | "inf")
                    || (number
                        && !bare.starts_with("0x")
                        && bare.parse::<f64>().is_ok_and(|v| !v.is_finite()));
                if bad {
                    return Some((line, start - line_start + 1, token.to_owned()));
                }
            }
            _ => i += 1,
        }
    }
    None
}

/// A RON file's syntax error as `PATH:LINE:COLUMN: what`; a file that stops before it is
/// complete (an editor's half-written save) says so, rather than what the parser expected
/// past its end.
#[must_use]
pub fn ron_error(path: &std::path::Path, text: &str, e: &ron::error::SpannedError) -> String {
    let rest_blank = text
        .lines()
        .skip(e.position.line.saturating_sub(1))
        .collect::<Vec<_>>()
        .concat()
        .chars()
        .skip(e.position.col.saturating_sub(1))
        .all(char::is_whitespace);
    let what = if rest_blank {
        format!("the file ends before it is complete ({})", e.code)
    } else {
        e.code.to_string()
    };
    format!(
        "{}:{}:{}: {what}",
        path.display(),
        e.position.line,
        e.position.col
    )
}

#[cfg(test)]
mod tests {
    use super::first_non_finite;

    #[test]
    fn finds_nan_inf_and_overflow_but_not_names_or_strings() {
        assert_eq!(first_non_finite("(a: 1.5, b: -2e3, c: 0x1F)"), None);
        assert_eq!(
            first_non_finite("(name: \"NaN inf 1e999\", inf_m: 2)"),
            None
        );
        assert_eq!(first_non_finite("// NaN\n(a: 1)"), None);
        assert_eq!(
            first_non_finite("(\n  a: 1,\n  b: NaN,\n)"),
            Some((3, 6, "NaN".into()))
        );
        assert_eq!(first_non_finite("(x: -inf)"), Some((1, 5, "-inf".into())));
        assert_eq!(first_non_finite("(x: 1e999)"), Some((1, 5, "1e999".into())));
    }
}
