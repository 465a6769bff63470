//! quietwheel-worker: a stateless evaluator process. Start as many as the machines allow;
//! they find the masters on the network, evaluate the designs they are sent and publish
//! the results.

use clap::Parser;
use quietwheel_worker::{NetworkArgs, WorkerOptions, default_worker_id, run_worker};
use std::process::ExitCode;
use std::time::Duration;

/// Evaluate candidate wheel designs for quietwheel masters on the network.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(flatten)]
    network: NetworkArgs,
    /// Evaluations run at once by this process (one per core is a good choice).
    #[arg(long, default_value_t = 1)]
    slots: u32,
    /// Jobs requested beyond the slots, so the next one is at hand.
    #[arg(long, default_value_t = 1)]
    prefetch: u32,
    /// Serve only this run id (default: every run found on the network).
    #[arg(long)]
    run: Option<String>,
    /// Worker id on the network (default: host name, process id and a random suffix).
    #[arg(long)]
    id: Option<String>,
    /// Seconds to wait for a config from the master.
    #[arg(long, default_value_t = 10.0)]
    config_timeout: f64,
    /// Most finite elements of one evaluation's mesh (about 1.6 GB per evaluation at
    /// 12 000); designs beyond it are reported as errors.
    #[arg(long, default_value_t = quietwheel_core::EvaluationLimits::default().max_mesh_elements)]
    max_mesh_elements: usize,
    /// Seconds one evaluation may take; a design past it is reported as an error.
    #[arg(long, default_value_t = 3600.0)]
    max_evaluation_s: f64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,zenoh=warn".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    if !(cli.config_timeout.is_finite() && cli.config_timeout > 0.0 && cli.config_timeout < 3600.0)
    {
        eprintln!(
            "error: --config-timeout must be between 0 and 3600 s, got {}",
            cli.config_timeout
        );
        return ExitCode::from(2);
    }
    let mut options = WorkerOptions::new(cli.id.unwrap_or_else(default_worker_id));
    options.slots = cli.slots;
    options.prefetch = cli.prefetch;
    options.prefix = cli.network.prefix.clone();
    options.run = cli.run;
    options.config_timeout = Duration::from_secs_f64(cli.config_timeout);
    options.limits.max_mesh_elements = cli.max_mesh_elements;
    if !(cli.max_evaluation_s.is_finite() && cli.max_evaluation_s > 0.0) {
        eprintln!(
            "error: --max-evaluation-s must be a number of seconds > 0, got {}",
            cli.max_evaluation_s
        );
        return ExitCode::from(2);
    }
    options.max_evaluation = Duration::from_secs_f64(cli.max_evaluation_s.min(1e9));
    if let Err(e) = options
        .check()
        .and_then(|_| cli.network.zenoh_config().map(|_| ()))
    {
        eprintln!("error: {e:#}");
        return ExitCode::from(2);
    }
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::from(1);
        }
    };
    let result = runtime.block_on(async move {
        let session = cli.network.open().await?;
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        tokio::spawn(async move {
            wait_for_stop_signal().await;
            let _ = stop_tx.send(true);
        });
        let outcome = run_worker(session.clone(), options, stop_rx).await;
        let _ = tokio::time::timeout(Duration::from_secs(2), session.close()).await;
        outcome
    });
    // An evaluation still running on a blocking thread (a stuck design) must not keep the
    // process alive: its job goes to another worker when this one's token disappears.
    runtime.shutdown_timeout(Duration::from_millis(200));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// Ctrl-C or SIGTERM.
async fn wait_for_stop_signal() {
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => {
                    let _ = tokio::signal::ctrl_c().await;
                    return;
                }
            };
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
