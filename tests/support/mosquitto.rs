//! A Mosquitto broker of a test's or benchmark's own (Debian's `mosquitto`): on a free
//! loopback port, with a config file written for it, ready when it takes connections;
//! stopped as a service manager stops it, and started again on the same port.
#![allow(dead_code)] // each user takes what it needs

use std::io::BufRead as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use pns_station::mqtt::BrokerUrl;

/// A Mosquitto of the test's own.
pub struct Mosquitto {
    child: Option<Child>,
    pub port: u16,
    dir: PathBuf,
}

fn mosquitto_bin() -> PathBuf {
    for d in ["/usr/sbin", "/usr/bin", "/usr/local/sbin"] {
        let p = Path::new(d).join("mosquitto");
        if p.exists() {
            return p;
        }
    }
    PathBuf::from("mosquitto")
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// A Mosquitto password file in `dir` with one user, made by `mosquitto_passwd`.
pub fn password_file(dir: &Path, user: &str, password: &str) -> PathBuf {
    let path = dir.join("passwords");
    let ok = Command::new("mosquitto_passwd")
        .args(["-c", "-b"])
        .arg(&path)
        .args([user, password])
        .status()
        .expect("mosquitto_passwd");
    assert!(ok.success());
    path
}

pub fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-mqtt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

impl Mosquitto {
    /// A plain client that only publishes (a station or a stranger played by hand), its
    /// connection driven on a thread of its own; `queue` requests may wait.
    pub fn publishing_client(&self, id: &str, queue: usize) -> rumqttc::Client {
        self.client_as(id, queue, None)
    }

    /// [`Self::publishing_client`] logged in as `user` with `password`; it may send
    /// messages of up to 64 MB.
    pub fn client_as(
        &self,
        id: &str,
        queue: usize,
        login: Option<(&str, &str)>,
    ) -> rumqttc::Client {
        let mut opts = rumqttc::MqttOptions::new(id, "127.0.0.1", self.port);
        opts.set_keep_alive(Duration::from_secs(5));
        opts.set_max_packet_size(64 << 20, 64 << 20);
        if let Some((u, p)) = login {
            opts.set_credentials(u, p);
        }
        let (client, mut conn) = rumqttc::Client::new(opts, queue);
        std::thread::Builder::new()
            .name(id.to_owned())
            .spawn(move || for _ in conn.iter() {})
            .expect("thread");
        client
    }

    /// Starts a broker with `extra` lines in its config (listener options follow the
    /// `listener` line).
    pub fn start(dir: &Path, listener_extra: &str, extra: &str) -> Self {
        let port = free_port();
        let root =
            std::os::unix::fs::MetadataExt::uid(&std::fs::metadata("/proc/self").expect("proc"))
                == 0;
        let conf = format!(
            "listener {port} 127.0.0.1\n{listener_extra}\npersistence true\n\
             persistence_location {}/\nlog_dest file {}/mosquitto.log\nlog_type all\n{}{extra}\n",
            dir.display(),
            dir.display(),
            if root { "user root\n" } else { "" },
        );
        std::fs::write(dir.join("mosquitto.conf"), conf).expect("conf");
        let mut m = Self {
            child: None,
            port,
            dir: dir.to_owned(),
        };
        m.run();
        m
    }

    pub fn run(&mut self) {
        let child = Command::new(mosquitto_bin())
            .arg("-c")
            .arg(self.dir.join("mosquitto.conf"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("mosquitto (Debian package mosquitto) runs");
        self.child = Some(child);
        // Ready when it takes connections, not after a sleep.
        let until = Instant::now() + Duration::from_secs(20);
        while std::net::TcpStream::connect(("127.0.0.1", self.port)).is_err() {
            assert!(Instant::now() < until, "mosquitto never listened");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Stops it as a service manager does (SIGTERM: it saves its sessions), and waits.
    pub fn stop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = Command::new("kill")
                .arg("-TERM")
                .arg(c.id().to_string())
                .status();
            let _ = c.wait();
        }
    }

    /// Kills it (SIGKILL: it saves nothing more), and waits.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Its URL, anonymous (the user said so: `--insecure-broker`).
    pub fn url(&self) -> BrokerUrl {
        let mut u = BrokerUrl::parse(&format!("mqtt://127.0.0.1:{}", self.port)).expect("url");
        u.insecure = true;
        u
    }

    /// Its URL as `user` (percent-encoded as in a URL), the password in a file of its own;
    /// `extra` query options (`&key_file=…`) after it.
    pub fn url_as(&self, user: &str, password: &str, extra: &str) -> BrokerUrl {
        BrokerUrl::parse(&self.url_text_as(user, password, extra)).expect("url")
    }

    /// [`Self::url_as`] as text, for a command line.
    pub fn url_text_as(&self, user: &str, password: &str, extra: &str) -> String {
        let file = self
            .dir
            .join(format!("password-of-{}", user.replace('%', "_")));
        std::fs::write(&file, format!("{password}\n")).expect("password file");
        format!(
            "mqtt://{user}@127.0.0.1:{}?password_file={}{extra}",
            self.port,
            file.display()
        )
    }

    /// Lines of its log containing `what`.
    pub fn log_lines(&self, what: &str) -> usize {
        std::fs::File::open(self.dir.join("mosquitto.log")).map_or(0, |f| {
            std::io::BufReader::new(f)
                .lines()
                .map_while(Result::ok)
                .filter(|l| l.contains(what))
                .count()
        })
    }
}

impl Drop for Mosquitto {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
