//! Zenoh session setup shared by the master and the worker: peer mode with multicast
//! scouting on the LAN by default; router endpoints (client mode) for labs across subnets;
//! a Zenoh config file for anything else. Command-line flags are applied on top of the file.

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Network options of every quietwheel process.
#[derive(Args, Clone, Debug, Default)]
pub struct NetworkArgs {
    /// Zenoh mode: `peer` (default; finds other peers on the LAN by multicast) or `client`
    /// (connects only to the routers given with --connect).
    #[arg(long, value_enum, default_value_t = Mode::Peer)]
    pub mode: Mode,
    /// Endpoint to connect to, e.g. tcp/192.168.1.10:7447 (repeatable).
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Disable multicast scouting (use with explicit --connect/--listen endpoints).
    #[arg(long)]
    pub no_multicast: bool,
    /// Zenoh configuration file (JSON5); the flags above override it.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<PathBuf>,
    /// Key prefix shared by the master and its workers.
    #[arg(long, default_value = quietwheel_protocol::keys::DEFAULT_PREFIX)]
    pub prefix: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_make_a_valid_zenoh_config() {
        let args = NetworkArgs::loopback(
            vec!["tcp/127.0.0.1:7447".into()],
            vec!["tcp/127.0.0.1:7448".into()],
        );
        assert!(args.zenoh_config().is_ok());
        let client = NetworkArgs {
            mode: Mode::Client,
            ..NetworkArgs::default()
        };
        assert!(client.zenoh_config().is_err(), "client mode needs a router");
        let bad_prefix = NetworkArgs {
            prefix: "a/*".into(),
            ..NetworkArgs::default()
        };
        assert!(bad_prefix.zenoh_config().is_err());
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    #[default]
    Peer,
    Client,
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

impl NetworkArgs {
    /// Loopback-only settings, as the tests use them.
    pub fn loopback(listen: Vec<String>, connect: Vec<String>) -> Self {
        Self {
            mode: Mode::Peer,
            connect,
            listen,
            no_multicast: true,
            zenoh_config: None,
            prefix: quietwheel_protocol::keys::DEFAULT_PREFIX.into(),
        }
    }

    /// The Zenoh configuration these options describe.
    pub fn zenoh_config(&self) -> Result<zenoh::Config> {
        quietwheel_protocol::keys::check_prefix(&self.prefix).context("--prefix")?;
        let mut config = match &self.zenoh_config {
            Some(path) => zenoh::Config::from_file(path)
                .map_err(|e| anyhow::anyhow!("--zenoh-config {}: {e}", path.display()))?,
            None => zenoh::Config::default(),
        };
        let set = |config: &mut zenoh::Config, key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("zenoh setting {key} = {value}: {e}"))
        };
        let mode = match self.mode {
            Mode::Peer => "peer",
            Mode::Client => "client",
        };
        set(&mut config, "mode", format!("{mode:?}"))?;
        if self.mode == Mode::Client && self.connect.is_empty() && self.zenoh_config.is_none() {
            bail!("--mode client needs at least one --connect ENDPOINT of a Zenoh router");
        }
        if self.zenoh_config.is_none() {
            // Retry a connection soon: a worker is often started before its master.
            set(
                &mut config,
                "connect/retry",
                "{period_init_ms: 200, period_max_ms: 2000, period_increase_factor: 2}".into(),
            )?;
        }
        if !self.connect.is_empty() {
            set(&mut config, "connect/endpoints", json_list(&self.connect))?;
        }
        if !self.listen.is_empty() {
            set(&mut config, "listen/endpoints", json_list(&self.listen))?;
        }
        if self.no_multicast {
            set(&mut config, "scouting/multicast/enabled", "false".into())?;
        }
        Ok(config)
    }

    /// Opens the Zenoh session.
    pub async fn open(&self) -> Result<zenoh::Session> {
        let config = self.zenoh_config()?;
        zenoh::open(config)
            .await
            .map_err(|e| anyhow::anyhow!("cannot open the Zenoh session: {e}"))
    }
}
