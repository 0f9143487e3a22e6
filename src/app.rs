//! The window (placeholder until the window issue lands).

use crate::cli::SceneArgs;
use clap::Args;

/// Options of the window.
#[derive(Debug, Clone, Args)]
pub struct WindowArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Opens the window.
pub fn run(_args: &WindowArgs) -> Result<(), String> {
    Err("the window is not built yet: use `render`".into())
}
