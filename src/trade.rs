//! The speed/accuracy study (placeholder until the trade issue lands).

use clap::Args;

/// Options of `trade`.
#[derive(Debug, Clone, Args)]
pub struct TradeArgs {}

/// Runs `trade`.
pub fn run(_args: &TradeArgs) -> Result<(), String> {
    Err("`trade` is not built yet".into())
}
