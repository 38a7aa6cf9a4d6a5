#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod chart;
mod library;
mod run;
mod stance;

pub use library::library_svg;
pub use run::run_svg;
pub use stance::{kappa_gamma_svg, morph_svg, polygon_svg};

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The drawing backend failed.
    #[error("drawing the SVG failed: {0}")]
    Draw(String),
    /// A morph could not be evaluated for the figure.
    #[error(transparent)]
    Morph(#[from] morph::MorphError),
    /// There is nothing to draw.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}
