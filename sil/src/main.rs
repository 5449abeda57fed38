fn main() {
    eprintln!("sil: the SIL harness is not built yet");
    std::process::exit(2);
}
