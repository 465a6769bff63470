//! The authenticated deployments of the README, as processes over 127.0.0.1: Zenoh's QUIC
//! transport (TLS 1.3) with mutual certificates from a lab CA (made here with the `openssl`
//! command line), and Zenoh's user/password authentication. The legitimate worker serves the run,
//! which ends with the result of the plain embedded run (about 2500 jobs in a tight loop, the
//! load under which zenoh's TLS-over-TCP link failed); a client with a certificate of
//! another CA, a plain TCP client and a client with a wrong password never join it.

use quietwheel_tests::*;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const RUN_TIMEOUT: Duration = Duration::from_secs(180);

const CONFIG: &str = r#"
[run]
name = "secure"
seed = 4
objective = "rastrigin"

[ga]
population = 50
max_generations = 60
stall_generations = 60

[[genes]]
name = "x1"
lower = -5.12
upper = 5.12

[[genes]]
name = "x2"
lower = -5.12
upper = 5.12

[problem.constrained_rastrigin]
min_sum = -100.0
cost_ms = 0
"#;

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the openssl command line (Debian package openssl) makes the test certificates");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CA (`<ca>.pem`, `<ca>.key`) and, signed by it, a certificate `<name>.pem` with key
/// `<name>.key` for 127.0.0.1 and localhost, good for servers and clients.
fn issue(dir: &Path, ca: &str, names: &[&str]) {
    let subject = format!("/CN={ca}");
    openssl(
        dir,
        &[
            "req",
            "-x509",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-days",
            "30",
            "-keyout",
            &format!("{ca}.key"),
            "-out",
            &format!("{ca}.pem"),
            "-subj",
            &subject,
        ],
    );
    std::fs::write(
        dir.join("san.ext"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth,clientAuth\n",
    )
    .unwrap();
    for name in names {
        let subject = format!("/CN={name}");
        openssl(
            dir,
            &[
                "req",
                "-newkey",
                "rsa:2048",
                "-nodes",
                "-keyout",
                &format!("{name}.key"),
                "-out",
                &format!("{name}.csr"),
                "-subj",
                &subject,
            ],
        );
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                &format!("{name}.csr"),
                "-CA",
                &format!("{ca}.pem"),
                "-CAkey",
                &format!("{ca}.key"),
                "-CAcreateserial",
                "-days",
                "30",
                "-out",
                &format!("{name}.pem"),
                "-extfile",
                "san.ext",
            ],
        );
    }
}

/// A Zenoh peer configuration without scouting, listening on or connecting to
/// `endpoint`, with the `transport` section given (JSON5 body), written to `dir/file`.
fn peer_config(dir: &Path, file: &str, listen: bool, endpoint: &str, transport: &str) {
    let (listen, connect) = if listen {
        (format!("[\"{endpoint}\"]"), "[]".to_string())
    } else {
        ("[]".to_string(), format!("[\"{endpoint}\"]"))
    };
    let text = format!(
        r#"{{
  mode: "peer",
  scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
  listen: {{ endpoints: {listen} }},
  connect: {{ endpoints: {connect} }},
  transport: {transport},
}}
"#
    );
    std::fs::write(dir.join(file), text).unwrap();
}

/// A Zenoh configuration: QUIC with mutual certificates against `ca`, this side's
/// certificate `name`; listening on or connecting to `endpoint`.
fn tls_config(dir: &Path, file: &str, ca: &str, name: &str, listen: bool, endpoint: &str) {
    let path = |f: String| dir.join(f).display().to_string();
    let transport = format!(
        r#"{{ link: {{ tls: {{
    root_ca_certificate: "{ca}",
    enable_mtls: true,
    listen_private_key: "{key}", listen_certificate: "{cert}",
    connect_private_key: "{key}", connect_certificate: "{cert}",
  }} }} }}"#,
        ca = path(format!("{ca}.pem")),
        key = path(format!("{name}.key")),
        cert = path(format!("{name}.pem")),
    );
    peer_config(dir, file, listen, endpoint, &transport);
}

/// A Zenoh configuration with user/password authentication over TCP.
fn password_config(
    dir: &Path,
    file: &str,
    user: &str,
    password: &str,
    listen: bool,
    endpoint: &str,
) {
    let transport = format!(
        r#"{{ auth: {{ usrpwd: {{ user: "{user}", password: "{password}", dictionary_file: "{dictionary}" }} }} }}"#,
        dictionary = dir.join("users.txt").display()
    );
    peer_config(dir, file, listen, endpoint, &transport);
}

fn zenoh_config_flag(dir: &Path, file: &str) -> Vec<String> {
    vec![
        "--zenoh-config".into(),
        dir.join(file).display().to_string(),
    ]
}

/// The plain embedded run the secured runs must reproduce.
fn reference(dir: &Path) -> String {
    let config = write_config(dir, "secure", CONFIG);
    reproducible_result(&run_embedded(
        dir,
        "reference",
        &config,
        "secure-reference",
        1,
    ))
}

/// Runs the study with a master on `master_config`, the worker `good` on `good_config`
/// and intruders that must never join; checks the result and who served it.
fn secured_run(
    dir: &Path,
    name: &str,
    master_config: &str,
    good_config: &str,
    intruders: &[(&str, Vec<String>)],
) -> String {
    let config = dir.join("secure.toml");
    let run_dir = dir.join(name);
    let mut master = start_master(
        &format!("{name}-master"),
        &config,
        &run_dir,
        name,
        0,
        zenoh_config_flag(dir, master_config),
        dir,
    );
    let good_id = format!("{name}-good");
    let _good = start_worker(&good_id, zenoh_config_flag(dir, good_config), &[], dir);
    let mut bad: Vec<Process> = intruders
        .iter()
        .map(|(id, network)| start_worker(id, network.clone(), &[], dir))
        .collect();
    let status = master.wait(RUN_TIMEOUT);
    assert!(status.success(), "{name}: {}", tail(&master.log_text(), 30));
    let workers: std::collections::HashSet<String> =
        column(&run_dir, "worker").into_iter().collect();
    assert_eq!(
        workers,
        std::collections::HashSet::from([good_id]),
        "{name}"
    );
    for intruder in &mut bad {
        intruder.assert_running();
        let log = intruder.log_text();
        assert!(
            !log.contains("joined run"),
            "{name}: {} joined: {log}",
            intruder.name
        );
    }
    reproducible_result(&run_dir)
}

#[test]
fn mutual_tls_and_passwords_keep_other_clients_out() {
    let dir = scratch("secure");
    let reference = reference(&dir);
    issue(&dir, "lab-ca", &["master", "worker"]);
    issue(&dir, "other-ca", &["intruder"]);

    let port = free_port();
    let tls = format!("quic/127.0.0.1:{port}");
    tls_config(&dir, "master-tls.json5", "lab-ca", "master", true, &tls);
    tls_config(&dir, "worker-tls.json5", "lab-ca", "worker", false, &tls);
    tls_config(
        &dir,
        "intruder-tls.json5",
        "lab-ca",
        "intruder",
        false,
        &tls,
    );
    let result = secured_run(
        &dir,
        "tls",
        "master-tls.json5",
        "worker-tls.json5",
        &[
            (
                "tls-foreign-ca",
                zenoh_config_flag(&dir, "intruder-tls.json5"),
            ),
            (
                "tls-plain-tcp",
                vec![
                    "--no-multicast".into(),
                    "--connect".into(),
                    format!("tcp/127.0.0.1:{port}"),
                ],
            ),
        ],
    );
    assert_eq!(result, reference, "the QUIC run");

    std::fs::write(dir.join("users.txt"), "master:m-secret\nworker:w-secret\n").unwrap();
    let port = free_port();
    let tcp = format!("tcp/127.0.0.1:{port}");
    password_config(&dir, "master-pwd.json5", "master", "m-secret", true, &tcp);
    password_config(&dir, "worker-pwd.json5", "worker", "w-secret", false, &tcp);
    password_config(&dir, "intruder-pwd.json5", "worker", "guessed", false, &tcp);
    let result = secured_run(
        &dir,
        "pwd",
        "master-pwd.json5",
        "worker-pwd.json5",
        &[(
            "pwd-wrong-password",
            zenoh_config_flag(&dir, "intruder-pwd.json5"),
        )],
    );
    assert_eq!(result, reference, "the password run");
}
