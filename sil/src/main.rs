//! `sil`: reproduce the paper's Table V, run one case, or sweep cases.
use clap::Parser;

mod cli;

fn main() {
    let args = cli::Cli::parse();
    if let Err(e) = cli::main_with(args) {
        eprintln!("sil: {}", e.report());
        std::process::exit(1);
    }
}
