//! The `decochain` command-line tool; everything lives in [`decochain::cli`].

fn main() -> std::process::ExitCode {
    decochain::cli::main_with(std::env::args_os())
}
