//! The `artic` operator CLI. See `artic --help`.

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`artic bench … | head`), as Unix tools do.
    // SAFETY: resetting a signal disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    artic_cli::commands::run(artic_cli::commands::Cli::parse())
}
