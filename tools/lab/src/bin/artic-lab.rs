//! `artic-lab`: the benchmarks, the soak and the demo (also run as `artic demo`, `artic bench …`).

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`artic bench … | head`), as Unix tools do.
    // SAFETY: resetting a signal disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    artic_lab::run(artic_lab::Cli::parse())
}
