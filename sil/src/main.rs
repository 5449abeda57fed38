//! `sil`: reproduce the paper's Table V, run one case, sweep cases and merge their shards, run
//! both scalars back to back, the encounters that must not brake, or the fault sweep.
use clap::Parser;

mod cli;

fn main() {
    let args = cli::Cli::parse();
    if let Err(e) = cli::main_with(args) {
        eprintln!("sil: {}", e.report());
        std::process::exit(1);
    }
}
