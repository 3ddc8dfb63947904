//! The Markdown and HTML pieces of the reports: tables, escaped text, embedded images.

use base64::Engine;
use std::path::Path;

/// A Markdown table whose first row is the header.
pub(super) fn markdown_table(rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    for (i, r) in rows.iter().enumerate() {
        s += &format!("| {} |\n", r.join(" | "));
        if i == 0 {
            s += &format!("|{}\n", "---|".repeat(r.len()));
        }
    }
    s
}

/// An HTML table whose first row is the header, every cell escaped.
pub(super) fn html_table(rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n");
    for (i, r) in rows.iter().enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        s += "<tr>";
        for c in r {
            s += &format!("<{tag}>{}</{tag}>", html_escape(c));
        }
        s += "</tr>\n";
    }
    s + "</table>\n"
}

/// `s` with `&`, `<` and `>` escaped for HTML text.
pub(super) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The PNG file at `path` as an `<img>` with the image inline (base64); empty if unreadable.
pub(super) fn embed_png(path: &Path) -> String {
    match std::fs::read(path) {
        Ok(b) => format!(
            "<img alt=\"{}\" src=\"data:image/png;base64,{}\"/>",
            path.file_name().unwrap_or_default().to_string_lossy(),
            base64::engine::general_purpose::STANDARD.encode(b)
        ),
        Err(_) => String::new(),
    }
}
