//! Rendering diagnostics for people: the offending source line for located problems
//! (miette), the field path and hint for the rest.

use std::fmt;

use bragg_model::{Diagnostic, Severity};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceSpan};

/// One diagnostic with the source it refers to, as miette wants it.
#[derive(Debug)]
struct Report<'a> {
    file: &'a str,
    diagnostic: &'a Diagnostic,
    source: Option<NamedSource<String>>,
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = self.diagnostic;
        match d.location {
            Some(loc) => write!(f, "{}:{}:{}: ", self.file, loc.line, loc.column)?,
            None => write!(f, "{}: ", self.file)?,
        }
        if !d.path.is_empty() {
            write!(f, "{}: ", d.path)?;
        }
        write!(f, "{}", d.message)
    }
}

impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diagnostic.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.diagnostic
            .hint
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let loc = self.diagnostic.location?;
        self.source.as_ref()?;
        let span = SourceSpan::from((loc.index, 1));
        Some(Box::new(std::iter::once(
            LabeledSpan::new_primary_with_span(Some("here".to_owned()), span),
        )))
    }
}

/// Render `diagnostic` about `file` (whose text is `text`, when it is text).
pub fn render(file: &str, text: Option<&str>, diagnostic: &Diagnostic, color: bool) -> String {
    let source = match (diagnostic.location, text) {
        (Some(loc), Some(text)) if loc.index <= text.len() => {
            Some(NamedSource::new(file, text.to_owned()).with_language("yaml"))
        }
        _ => None,
    };
    let report = Report {
        file,
        diagnostic,
        source,
    };
    let theme = if color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_links(false)
        .with_width(100);
    let mut out = String::new();
    if handler.render_report(&mut out, &report).is_err() {
        // Rendering into a String cannot fail; fall back to the plain form regardless.
        out = format!("{report}\n");
    }
    out
}
