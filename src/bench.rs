//! Frame-time measurement (placeholder until the benchmark issue lands).

use crate::cli::SceneArgs;
use clap::Args;

/// Options of `bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
}

/// Runs `bench`.
pub fn run(_args: &BenchArgs) -> Result<(), String> {
    Err("`bench` is not built yet".into())
}
