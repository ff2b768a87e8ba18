use clap::{Parser, Subcommand};
use lucent::app::profile_cmd::{run_fit, run_profile, FitArgs, ProfileArgs};

/// Lucent: real-time rendering of translucent materials (units: mm).
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Tabulate (and optionally plot) a diffusion profile R(r).
    Profile(ProfileArgs),
    /// Fit a sum of Gaussians to a profile and write a fit file.
    Fit(FitArgs),
}

fn main() {
    env_logger::init();
    let result = match Cli::parse().command {
        Command::Profile(a) => run_profile(&a),
        Command::Fit(a) => run_fit(&a),
    };
    if let Err(e) = result {
        // One line, no backtrace, whatever RUST_BACKTRACE says.
        eprintln!("Error: {e:#}");
        std::process::exit(1);
    }
}
