//! The handover as one printable HTML page: self-contained (no script, no image, no font or
//! style sheet fetched), UTF-8, A4 when printed — the site's summary on the first page, then a
//! page per resident. Every name and word from the site or a user is escaped, so a resident
//! called `<b>` is shown as written; a name in Hangul is marked `lang="ko"`, so the browser
//! picks a Korean face from the font list (Noto Sans CJK KR, which the station's packages
//! install, or the system's).

use std::fmt::Write as _;

use super::{Handover, Section};

/// The fonts asked for, in order: Latin, then Korean, Japanese and Chinese faces of Noto (the
/// station's), then each system's own.
pub const FONTS: &str = "\"Noto Sans\", \"DejaVu Sans\", \"Noto Sans CJK KR\", \"Noto Sans KR\", \
     \"Source Han Sans K\", \"Malgun Gothic\", \"Apple SD Gothic Neo\", \"NanumGothic\", \
     \"Noto Sans CJK JP\", \"Noto Sans CJK SC\", sans-serif";

/// `text` safe in HTML text and in a quoted attribute.
#[must_use]
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Whether `text` holds Hangul.
fn hangul(text: &str) -> bool {
    text.chars().any(|c| {
        matches!(c, '\u{AC00}'..='\u{D7A3}' | '\u{1100}'..='\u{11FF}' | '\u{3130}'..='\u{318F}')
    })
}

const STYLE: &str = "
@page { size: A4; margin: 14mm 16mm; }
html { font-family: FONTS; font-size: 11pt; line-height: 1.45; color: #111; }
body { margin: 0 auto; max-width: 46em; padding: 1em; }
h1 { font-size: 1.4em; margin: 0 0 0.2em; }
h2 { font-size: 1.2em; margin: 1.2em 0 0.3em; border-bottom: 1px solid #999; }
p.sub { margin: 0 0 1em; color: #444; }
ul { list-style: none; padding: 0; margin: 0; }
li { margin: 0.15em 0; padding-left: 0.5em; border-left: 3px solid transparent; }
li.detail { margin-left: 1.5em; color: #333; }
li.marked { font-weight: bold; border-left-color: #b00; }
section.resident { break-inside: avoid; }
@media print {
  body { max-width: none; padding: 0; }
  section.resident { break-before: page; }
}
";

fn section(out: &mut String, s: &Section, class: &str) {
    let lang = if hangul(&s.title) { " lang=\"ko\"" } else { "" };
    let _ = writeln!(out, "<section class=\"{class}\">");
    let _ = writeln!(out, "<h2{lang}>{}</h2>", escape(&s.title));
    out.push_str("<ul>\n");
    for l in &s.lines {
        let mut classes = Vec::new();
        if l.detail {
            classes.push("detail");
        }
        if l.marked {
            classes.push("marked");
        }
        let class = if classes.is_empty() {
            String::new()
        } else {
            format!(" class=\"{}\"", classes.join(" "))
        };
        let lang = if hangul(&l.text) { " lang=\"ko\"" } else { "" };
        let _ = writeln!(out, "<li{class}{lang}>{}</li>", escape(&l.text));
    }
    out.push_str("</ul>\n</section>\n");
}

/// The page.
#[must_use]
pub fn page(h: &Handover) -> String {
    let mut out = String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n");
    out.push_str("<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(out, "<title>Shift handover {}</title>", escape(&h.date));
    let _ = writeln!(out, "<style>{}</style>", STYLE.replace("FONTS", FONTS));
    out.push_str("</head>\n<body>\n");
    let _ = writeln!(
        out,
        "<h1>Shift handover</h1>\n<p class=\"sub\">{}</p>",
        escape(&h.title())
    );
    let mut sections = h.sections().into_iter();
    if let Some(site) = sections.next() {
        section(&mut out, &site, "site");
    }
    for s in sections {
        section(&mut out, &s, "resident");
    }
    out.push_str("</body>\n</html>\n");
    out
}

/// The text a reader sees in a page: tags dropped, entities read back (a test's way of
/// opening the page).
#[must_use]
pub fn visible_text(html: &str) -> String {
    let body = html.split_once("<body>").map_or(html, |(_, b)| b);
    let mut out = String::new();
    let mut in_tag = false;
    for c in body.chars() {
        match c {
            '<' => {
                in_tag = true;
                out.push(' ');
            }
            '>' => in_tag = false,
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    let text = out
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&");
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_is_escaped_and_read_back_as_written() {
        let name = "Mr <b>Park</b> & \"Sons\" 'Ltd'";
        let e = escape(name);
        assert!(
            !e.contains('<') && !e.contains('"') && !e.contains('\''),
            "{e}"
        );
        assert_eq!(visible_text(&format!("<body><h2>{e}</h2>")), name);
        assert!(hangul("김영희") && !hangul("Mrs Kim"));
    }
}
