//! The connection to a broker, on a thread of its own: it connects, subscribes anew after
//! each connect, reconnects after a cut with a back-off that doubles up to a cap (a refused
//! password waits the longest: no retry storm), and hands what happened to the caller's
//! thread through a channel. Publishing never waits: a request the client cannot take now is
//! said to have failed, and the caller keeps it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rumqttc::{
    Client, ConnectReturnCode, ConnectionError, Event, LastWill, MqttOptions, Packet, QoS,
    Transport,
};

use super::BrokerUrl;

/// The first wait before reconnecting, s.
pub const BACKOFF_FIRST_S: f64 = 0.25;
/// The longest wait before reconnecting after a cut, s.
pub const BACKOFF_CAP_S: f64 = 10.0;
/// The wait after the broker refused the login, s: a wrong password is not fixed by asking
/// again at once.
pub const REFUSED_WAIT_S: f64 = 30.0;

/// A message's payload, at most (bytes): one over it is dropped and counted by its topic.
/// Ours are under 64 KB; the broker may hold bigger ones from anyone who can publish.
pub const MAX_PAYLOAD: usize = 1 << 20;
/// The largest packet MQTT can carry (a remaining length of 4 bytes): taken off the wire and
/// dropped rather than refused, since a client that refuses a packet is cut off, and one
/// retained under a topic it subscribes to would cut it off at every reconnect.
const MQTT_MAX_PACKET: usize = 268_435_455;

/// What happened on the connection.
#[derive(Clone, Debug, PartialEq)]
pub enum Net {
    /// Connected (and subscribed anew).
    Up,
    /// A message arrived.
    Message {
        /// Its topic.
        topic: String,
        /// Its payload.
        payload: Vec<u8>,
        /// It was retained.
        retained: bool,
    },
    /// A message over [`MAX_PAYLOAD`] arrived and was dropped.
    Oversized {
        /// Its topic.
        topic: String,
        /// Its payload's size.
        bytes: usize,
    },
    /// The connection is down (why, and when the next try is, in words).
    Down(String),
}

/// A connection to a broker.
pub struct Link {
    client: Client,
    rx: crossbeam_channel::Receiver<Net>,
    stop: Arc<AtomicBool>,
    /// Connected now.
    pub connected: bool,
    /// The last word on the connection: "connected to …", "cannot reach …".
    pub status: String,
    /// The broker, as shown.
    pub shown: String,
}

/// What a link is for, beyond the broker's address.
pub struct LinkSpec {
    /// `station` or `viewer` (in the client id).
    pub role: &'static str,
    /// The site (in the client id).
    pub site: String,
    /// Topics to subscribe to after each connect.
    pub subscriptions: Vec<(String, QoS)>,
    /// The message the broker publishes when the connection is lost.
    pub will: Option<LastWill>,
    /// Wakes the caller when something happened (a window's repaint).
    pub wake: Option<Box<dyn Fn() + Send>>,
    /// A persistent session under this client id: the broker keeps the subscriptions and
    /// queues the `QoS` 1 messages missed while away, even across this program's restarts.
    /// `None`: a clean session under an id of this process's own.
    pub persistent_id: Option<String>,
}

impl Link {
    /// Starts connecting to `url` in the background. Fails only when the URL's options cannot
    /// be used (an unreadable CA file).
    pub fn start(url: &BrokerUrl, spec: LinkSpec) -> Result<Self, String> {
        if !url.insecure
            && let Some(why) = url.trust_problem()
        {
            return Err(why);
        }
        let id = spec
            .persistent_id
            .clone()
            .unwrap_or_else(|| super::client_id(spec.role, &spec.site));
        let mut opts = MqttOptions::new(id, url.host.clone(), url.port);
        opts.set_keep_alive(Duration::from_secs(5));
        // A persistent session only under an id that lasts (a new id each run would leave the
        // broker a session to keep for ever each time).
        opts.set_clean_session(spec.persistent_id.is_none());
        opts.set_max_packet_size(MQTT_MAX_PACKET, MAX_PAYLOAD + 64 * 1024);
        opts.set_inflight(64);
        if let Some(u) = &url.user {
            opts.set_credentials(u.clone(), url.password.clone().unwrap_or_default());
        }
        if let Some(w) = spec.will {
            opts.set_last_will(w);
        }
        if url.tls {
            opts.set_transport(Transport::tls_with_config(tls_config(url)?));
        }
        let (client, mut connection) = Client::new(opts, 256);
        // Bounded: a caller that stops taking holds the connection up (the broker keeps
        // what it cannot deliver) rather than memory growing without end.
        let (tx, rx) = crossbeam_channel::bounded(1 << 16);
        let stop = Arc::new(AtomicBool::new(false));
        let shown = url.shown();
        let run = Run {
            stop: stop.clone(),
            client: client.clone(),
            subs: spec.subscriptions,
            wake: spec.wake,
            broker: shown.clone(),
            tx,
        };
        std::thread::Builder::new()
            .name("pns-mqtt".into())
            .spawn(move || run.run(&mut connection))
            .map_err(|e| format!("cannot start the broker's thread: {e}"))?;
        Ok(Self {
            client,
            rx,
            stop,
            connected: false,
            status: format!("connecting to {shown}…"),
            shown,
        })
    }

    /// What happened since the last call.
    pub fn poll(&mut self) -> Vec<Net> {
        let got: Vec<Net> = self.rx.try_iter().collect();
        for n in &got {
            match n {
                Net::Up => {
                    self.connected = true;
                    self.status = format!("connected to {}", self.shown);
                }
                Net::Down(why) => {
                    self.connected = false;
                    self.status.clone_from(why);
                }
                Net::Message { .. } | Net::Oversized { .. } => {}
            }
        }
        got
    }

    /// Publishes, without waiting; false when the client could not take it now.
    #[must_use]
    pub fn publish(&self, topic: &str, qos: QoS, retain: bool, payload: Vec<u8>) -> bool {
        self.client.try_publish(topic, qos, retain, payload).is_ok()
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.client.try_disconnect();
    }
}

/// The connection's thread.
struct Run {
    stop: Arc<AtomicBool>,
    client: Client,
    subs: Vec<(String, QoS)>,
    wake: Option<Box<dyn Fn() + Send>>,
    broker: String,
    tx: crossbeam_channel::Sender<Net>,
}

impl Run {
    fn run(self, connection: &mut rumqttc::Connection) {
        let mut backoff = BACKOFF_FIRST_S;
        // Since when the connection is up: the back-off starts again from the shortest only
        // after a connection that lasted (one a poison message breaks at once does not).
        let mut up_since: Option<std::time::Instant> = None;
        let mut subscribe_due = false;
        let mut stop_seen: Option<std::time::Instant> = None;
        // Blocking: an event comes at least each keep-alive while connected, and each
        // connect attempt ends within its timeout. (Polling with a timeout would cancel a
        // connect, a TLS handshake or a write half done.)
        while let Ok(got) = connection.recv() {
            let stopping = self.stop.load(Ordering::Relaxed);
            if stopping {
                stop_seen.get_or_insert_with(std::time::Instant::now);
            }
            // Stopped: once the goodbye went out (or could not), or after a few seconds.
            if matches!(got, Ok(Event::Outgoing(rumqttc::Outgoing::Disconnect)))
                || (stopping && got.is_err())
                || stop_seen.is_some_and(|t| t.elapsed() > Duration::from_secs(3))
            {
                break;
            }
            if subscribe_due {
                subscribe_due = !self.subscribe();
            }
            if up_since.is_some_and(|t| t.elapsed() > Duration::from_secs(10)) {
                backoff = BACKOFF_FIRST_S;
            }
            if got.is_err() {
                up_since = None;
            }
            let note = match got {
                Ok(Event::Incoming(Packet::ConnAck(_))) => {
                    up_since = Some(std::time::Instant::now());
                    subscribe_due = !self.subscribe();
                    Net::Up
                }
                Ok(Event::Incoming(Packet::Publish(p))) if p.payload.len() > MAX_PAYLOAD => {
                    Net::Oversized {
                        topic: p.topic.chars().take(200).collect(),
                        bytes: p.payload.len(),
                    }
                }
                Ok(Event::Incoming(Packet::Publish(p))) => Net::Message {
                    topic: p.topic,
                    payload: p.payload.to_vec(),
                    retained: p.retain,
                },
                Ok(_) => continue,
                Err(e) => {
                    let (why, wait) = match &e {
                        ConnectionError::ConnectionRefused(
                            code @ (ConnectReturnCode::BadUserNamePassword
                            | ConnectReturnCode::NotAuthorized),
                        ) => (
                            format!(
                                "the broker {} refused the login ({code:?}): check the user \
                                 name and password",
                                self.broker
                            ),
                            REFUSED_WAIT_S,
                        ),
                        e => (describe(&self.broker, e), backoff),
                    };
                    backoff = (backoff * 2.0).min(BACKOFF_CAP_S);
                    let _ = self
                        .tx
                        .send(Net::Down(format!("{why}; trying again in {wait:.1} s")));
                    self.woken();
                    sleep_unless(&self.stop, wait);
                    if self.stop.load(Ordering::Relaxed) {
                        // Not one more connect for a link that is gone (a persistent id would
                        // take the session from the link that replaced it).
                        break;
                    }
                    continue;
                }
            };
            // The caller is gone (the link dropped): not a break, which would leave without a
            // goodbye and have the broker publish the last will later, over a new link's
            // "online"; the goodbye, or the 3 s above, ends the loop.
            let _ = self.tx.send(note);
            self.woken();
        }
    }

    /// Asks for the subscriptions; false when the client could not take the request now
    /// (it is asked again at the next event).
    fn subscribe(&self) -> bool {
        self.subs.is_empty()
            || self
                .client
                .try_subscribe_many(
                    self.subs
                        .iter()
                        .map(|(t, q)| rumqttc::SubscribeFilter::new(t.clone(), *q)),
                )
                .is_ok()
    }

    fn woken(&self) {
        if let Some(w) = &self.wake {
            w();
        }
    }
}

fn sleep_unless(stop: &AtomicBool, s: f64) {
    let until = std::time::Instant::now() + Duration::from_secs_f64(s);
    while std::time::Instant::now() < until && !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A connection error in words.
fn describe(broker: &str, e: &ConnectionError) -> String {
    match e {
        ConnectionError::Io(io) if io.kind() == std::io::ErrorKind::ConnectionRefused => {
            format!("cannot reach the broker {broker} (connection refused: is it running?)")
        }
        ConnectionError::Io(io) => format!("the connection to {broker} failed: {io}"),
        ConnectionError::Tls(t) => format!("TLS with {broker} failed: {t}"),
        ConnectionError::NetworkTimeout => format!("{broker} did not answer in time"),
        ConnectionError::ConnectionRefused(code) => {
            format!("the broker {broker} refused the connection ({code:?})")
        }
        e => format!("the connection to {broker} failed: {e}"),
    }
}

/// TLS with the ring provider: the URL's CA file, or the system's roots.
fn tls_config(url: &BrokerUrl) -> Result<rumqttc::TlsConfiguration, String> {
    use rustls::pki_types::CertificateDer;
    use rustls::pki_types::pem::PemObject as _;
    let mut roots = rustls::RootCertStore::empty();
    if let Some(ca) = &url.ca {
        let certs: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(ca)
            .and_then(Iterator::collect)
            .map_err(|e| format!("{}: not a PEM certificate file ({e})", ca.display()))?;
        if certs.is_empty() {
            return Err(format!("{}: no certificate in it", ca.display()));
        }
        for c in certs {
            roots
                .add(c)
                .map_err(|e| format!("{}: a certificate not usable ({e})", ca.display()))?;
        }
    } else {
        for c in rustls_native_certs::load_native_certs().certs {
            let _ = roots.add(c);
        }
        if roots.is_empty() {
            return Err(
                "no system CA certificates found: give the broker's CA as ?ca=FILE".to_owned(),
            );
        }
    }
    // ring rather than aws-lc-rs (which would need a C and cmake build): no post-quantum key
    // exchange, which Debian's Mosquitto with OpenSSL 3.0 does not offer either.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let config = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| format!("TLS: {e}"))?
        .with_root_certificates(roots)
        .with_no_client_auth();
    Ok(rumqttc::TlsConfiguration::Rustls(Arc::new(config)))
}
