//! Publishing the watched station to an MQTT broker, as the user chose (the window's *Publish
//! this station*, or `serve --mqtt`): started, restarted for a new source or new choices, and
//! stepped with the core, whether or not a window is drawn.
//!
//! A viewer is only a viewer: nothing publishes unless asked. The built-in demo is published
//! only when asked for the demo itself ([`PublishChoice::demo`]), and then under a site name
//! that says so (`demo-…`), so that invented residents never sit beside real sites.

use crate::app::{Feed, Session};
use crate::mqtt::BrokerUrl;
use crate::mqtt::publish::{Options, Publisher};

/// What the user asked to publish.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[allow(clippy::struct_excessive_bools)] // each is one of the user's on/off choices
pub struct PublishChoice {
    /// The broker's URL.
    pub url: String,
    /// The serial bytes too.
    pub raw: bool,
    /// Home Assistant discovery too.
    pub home_assistant: bool,
    /// A serial station may be published (*Publish this station*, `serve --mqtt`).
    pub serial: bool,
    /// The built-in demo may be published (as `demo-…`).
    pub demo: bool,
    /// The user said a broker with no login, or plain text over a network, may be used
    /// (`--insecure-broker`, the window's *Insecure broker*).
    pub insecure: bool,
}

/// The publisher, as the choice and the source want it.
#[derive(Default)]
pub struct Publishing {
    choice: Option<PublishChoice>,
    /// Publishing, while asked and the source is one to publish.
    pub publisher: Option<Publisher>,
    /// What the publisher was started for: the choice and the source's generation.
    started_for: Option<(PublishChoice, u64)>,
    /// Why publishing could not start.
    pub error: String,
}

impl Publishing {
    /// Publishes as `choice` says, or stops (`None`). Cheap when nothing changed.
    pub fn choose(&mut self, choice: Option<PublishChoice>) {
        self.choice = choice;
    }

    /// What was chosen.
    #[must_use]
    pub fn choice(&self) -> Option<&PublishChoice> {
        self.choice.as_ref()
    }

    /// Whether the source shown would be published under the choice: each kind only when
    /// the choice names it (the demo's permission does not publish a real station).
    #[must_use]
    pub fn publishes(choice: &PublishChoice, session: &Session) -> bool {
        match session.feed {
            Feed::Serial(_) => choice.serial,
            Feed::Demo(_) => choice.demo,
            Feed::Log(_) | Feed::None(_) => false,
        }
    }

    /// Keeps the publisher as the choice and the source want it, and runs it.
    pub fn tick(&mut self, session: &mut Session, dt_s: f64) {
        let want = self
            .choice
            .clone()
            .filter(|c| Self::publishes(c, session))
            .map(|c| (c, session.generation));
        if want != self.started_for {
            self.publisher = None;
            self.error.clear();
            self.started_for.clone_from(&want);
            if let Some((c, _)) = want {
                let outbox = matches!(session.feed, Feed::Serial(_))
                    .then(|| session.logs_dir.join(crate::mqtt::outbox::FILE_NAME));
                match BrokerUrl::parse(c.url.trim()).and_then(|mut url| {
                    url.insecure = c.insecure;
                    Publisher::start(
                        Options {
                            url,
                            raw: c.raw,
                            home_assistant: c.home_assistant,
                            outbox,
                        },
                        session,
                    )
                }) {
                    Ok(p) => self.publisher = Some(p),
                    Err(e) => self.error = e,
                }
            }
        }
        if let Some(p) = &mut self.publisher {
            p.tick(session, dt_s);
        }
    }
}
