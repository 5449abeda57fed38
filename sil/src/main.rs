//! `sil`: reproduce the paper's Table V, run one case, or sweep cases.
use clap::Parser;

fn main() {
    let cli = sil::cli::Cli::parse();
    if let Err(e) = sil::cli::main_with(cli) {
        eprintln!("sil: {e}");
        std::process::exit(1);
    }
}
