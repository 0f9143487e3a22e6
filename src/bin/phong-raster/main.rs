//! The `phong-raster` binary: the window by default, `render`, `bench` and `trade`.
//!
//! It is one user of the library: every module here goes through `phong_raster`'s public
//! API, and the library never imports any of them (a crate that depends on the library
//! with `default-features = false` compiles neither clap, indicatif nor minifb).

// `!(d > 0.0)` is used on purpose: it is true for NaN, which `d <= 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod animate;
mod bench;
mod budget;
mod cli;
mod compare;
mod trade;
mod trade_texture;
mod window;

use clap::{CommandFactory, FromArgMatches};
use cli::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let mut cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    cli::note_given(&mut cli, &matches);
    match cli::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}
