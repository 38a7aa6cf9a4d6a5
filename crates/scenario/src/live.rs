//! A run served live over the Foxglove WebSocket protocol (subprotocol `foxglove.sdk.v1`, the
//! `foxglove` crate's server; Foxglove's app opens it) while it runs: the same channels, schemas and messages as the
//! protobuf log (module `messages`), each sent once its control period has run.
//!
//! - Pacing: each period is sent at its simulated time divided by the rate (1: real time); a
//!   rate of 0 sends as fast as the run goes.
//! - A viewer that connects late still gets what is sent only once in a log: the fixed link
//!   frames, the robot, the environment and the phase's target polygon are sent again every
//!   second of simulated time.
//! - Times are the run's (s from its start, as ns), as in the log.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, WebSocketServer};

use crate::grid::Grid;
use crate::messages::{Encoder, CHANNELS};
use crate::{Run, Runner, Scenario, ScenarioError};

/// Where and how fast a live view is served.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    /// Host to bind (`127.0.0.1`: this machine only; `0.0.0.0`: every interface).
    pub host: String,
    /// TCP port; 0 picks a free one ([`Live::port`] says which).
    pub port: u16,
    /// Simulated seconds per wall-clock second (1: real time); 0 does not pace.
    pub rate: f64,
}

impl Default for LiveOptions {
    /// `127.0.0.1:8765` (Foxglove's default port), real time.
    fn default() -> Self {
        Self {
            host: "127.0.0.1".to_owned(),
            port: 8765,
            rate: 1.0,
        }
    }
}

/// Counts the subscriptions clients have made (the server counts the clients).
#[derive(Default)]
struct Watch {
    subscriptions: AtomicUsize,
}

impl ServerListener for Watch {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.subscriptions.fetch_add(1, Ordering::SeqCst);
    }
}

/// A live view of one run.
pub struct Live<'a> {
    /// The context the channels and the server share (held: they keep only a weak reference).
    _context: Arc<Context>,
    server: foxglove::WebSocketServerHandle,
    channels: BTreeMap<&'static str, Arc<RawChannel>>,
    encoder: Encoder<'a>,
    watch: Arc<Watch>,
    rate: f64,
    /// Wall clock and simulated time of the first period sent.
    start: Option<(Instant, f64)>,
    /// Simulated time the fixed messages were last sent (s).
    fixed_at: f64,
    events: usize,
    target: Vec<[f64; 2]>,
}

fn ns(t: f64) -> u64 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ns = (t.max(0.0) * 1e9).round() as u64;
    ns
}

/// Sends one message on `topic` to every subscribed client (a client that is gone misses it).
fn send(channels: &BTreeMap<&'static str, Arc<RawChannel>>, topic: &str, t: f64, bytes: &[u8]) {
    if let Some(c) = channels.get(topic) {
        c.log_with_meta(
            bytes,
            PartialMetadata {
                log_time: Some(ns(t)),
            },
        );
    }
}

impl<'a> Live<'a> {
    /// Starts the server for `sc`'s run and advertises every channel.
    ///
    /// # Errors
    /// [`ScenarioError::Live`] when the address cannot be bound or a channel not made, or for a
    /// rate that is negative or not finite.
    pub fn serve(sc: &'a Scenario, options: &LiveOptions) -> Result<Self, ScenarioError> {
        let address = format!("{}:{}", options.host, options.port);
        let err = |message: String| ScenarioError::Live {
            address: address.clone(),
            message,
        };
        if !(options.rate.is_finite() && options.rate >= 0.0) {
            return Err(err(format!(
                "rate: {} is not a finite number of simulated seconds per second, 0 or more",
                options.rate
            )));
        }
        let ctx = Context::new();
        let mut channels = BTreeMap::new();
        for (topic, schema) in CHANNELS {
            let (name, encoding, data) = schema.definition().map_err(|e| err(e.to_string()))?;
            let channel = ChannelBuilder::new(topic)
                .context(&ctx)
                .message_encoding("protobuf")
                .schema(foxglove::Schema::new(name, encoding, data))
                .build_raw()
                .map_err(|e| err(format!("channel {topic}: {e}")))?;
            channels.insert(topic, channel);
        }
        let watch = Arc::new(Watch::default());
        let server = WebSocketServer::new()
            .name(format!("stancekit simulate: {}", sc.file.name))
            .bind(options.host.clone(), options.port)
            .context(&ctx)
            .listener(Arc::clone(&watch) as Arc<dyn ServerListener>)
            .start_blocking()
            .map_err(|e| err(e.to_string()))?;
        Ok(Self {
            _context: ctx,
            server,
            channels,
            encoder: Encoder::new(sc, Grid::DEFAULT),
            watch,
            rate: options.rate,
            start: None,
            fixed_at: f64::NEG_INFINITY,
            events: 0,
            target: Vec::new(),
        })
    }

    /// The TCP port served.
    #[must_use]
    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Connected clients.
    #[must_use]
    pub fn clients(&self) -> usize {
        self.server.client_count()
    }

    /// Waits until a client has subscribed to a channel, or `stop` says so (checked every
    /// 50 ms); true for a subscription.
    pub fn wait_for_subscriber(&self, stop: &dyn Fn() -> bool) -> bool {
        while self.watch.subscriptions.load(Ordering::SeqCst) == 0 {
            if stop() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        true
    }

    /// Sends the last period of `run` (its events, its messages, and every second the fixed
    /// ones), then waits until its time comes at the view's rate. `runner` gives the polygon
    /// the phase ends in.
    pub fn period(&mut self, run: &Run, runner: &Runner) {
        let Some(s) = run.samples.last() else {
            return;
        };
        let t = s.t;
        // The encoder sends the phase's target with the period that starts it.
        let new_phase = self.encoder.starts_phase(s);
        if new_phase {
            self.target = runner
                .phase_target()
                .vertices()
                .iter()
                .map(|p| [p.x, p.y])
                .collect();
        }
        let channels = &self.channels;
        let mut emit =
            |topic: &str, t: f64, bytes: &[u8]| -> Result<(), Box<dyn std::error::Error>> {
                send(channels, topic, t, bytes);
                Ok(())
            };
        if t >= self.fixed_at + 1.0 {
            self.fixed_at = t;
            // Sending cannot fail (a client that is gone just misses it).
            let _ = self.encoder.fixed(t, &mut emit);
            if !new_phase {
                emit(
                    "/view/target_polygon",
                    t,
                    &self.encoder.target(t, &self.target),
                )
                .ok();
            }
        }
        for e in runner.events().iter().skip(self.events) {
            emit("/stancekit/events", e.t, &self.encoder.event(e.t, &e.text)).ok();
        }
        self.events = runner.events().len();
        let _ = self.encoder.period(run, s, &self.target, &mut emit);
        if self.rate > 0.0 {
            let (wall, t0) = *self.start.get_or_insert((Instant::now(), t));
            let due = Duration::from_secs_f64(((t - t0) / self.rate).max(0.0));
            if let Some(wait) = due.checked_sub(wall.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }

    /// Sends what a log adds at the end (a count of non-finite values, the failure).
    pub fn finish(&mut self, run: &Run) {
        let channels = &self.channels;
        let mut emit =
            |topic: &str, t: f64, bytes: &[u8]| -> Result<(), Box<dyn std::error::Error>> {
                send(channels, topic, t, bytes);
                Ok(())
            };
        // Sending cannot fail (a client that is gone just misses it).
        let _ = self.encoder.closing(run, &mut emit);
    }

    /// Stops the server (after sending what is queued).
    pub fn stop(self) {
        self.server.stop().wait_blocking();
    }
}
