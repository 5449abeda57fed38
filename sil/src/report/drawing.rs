//! What every drawing of the SIL can fail with (the figures themselves are [`crate::report::plot`]'s
//! and the studies').

use plotters::drawing::DrawingAreaErrorKind;

/// Why a drawing could not be made.
#[derive(Debug)]
pub enum PlotError {
    /// The report has none of the medium-set rows the scenario figure shows.
    NoMediumRows,
    /// There are no false-activation rows to draw.
    NoRows,
    /// The SVG could not be drawn or written.
    Draw(DrawingAreaErrorKind<std::io::Error>),
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PlotError::NoMediumRows => "the report has no medium-set rows to plot",
            PlotError::NoRows => "there are no false-activation rows to plot",
            PlotError::Draw(_) => "the drawing failed",
        })
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::NoMediumRows | PlotError::NoRows => None,
            PlotError::Draw(e) => Some(e),
        }
    }
}

impl From<DrawingAreaErrorKind<std::io::Error>> for PlotError {
    fn from(e: DrawingAreaErrorKind<std::io::Error>) -> PlotError {
        PlotError::Draw(e)
    }
}

/// A drawing, or why it could not be made.
pub type PlotResult = Result<(), PlotError>;
