//! The `phong-raster` binary: the window by default, `render`, `bench` and `trade`.
//!
//! It is one user of the library: every module here goes through `phong_raster`'s public
//! API, and the library never imports any of them (a crate that depends on the library
//! with `default-features = false` compiles neither clap, indicatif nor minifb).

// `!(d > 0.0)` is used on purpose: it is true for NaN, which `d <= 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod bench;
mod cli;
mod compare;
mod trade;
mod window;

use clap::Parser;
use cli::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}
