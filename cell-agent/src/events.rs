//! Where BuildKit's structured events go: `kitfleet.v1.BuildKitEvent`s into an `EventSink`
//! (a channel for the CLI and tests, Zenoh's `cells/<cell>/events` for the fleet).

use std::sync::{Arc, Mutex};

use wire::msg::BuildKitEvent;

/// Receives every event BuildKit emits, in order.
pub trait EventSink: Send + Sync {
    /// Take one event.
    fn emit(&self, event: BuildKitEvent);
}

/// Events into an unbounded tokio channel.
pub struct ChannelSink(pub tokio::sync::mpsc::UnboundedSender<BuildKitEvent>);

impl EventSink for ChannelSink {
    fn emit(&self, event: BuildKitEvent) {
        // A closed receiver means nobody is listening any more; building goes on.
        let _ = self.0.send(event);
    }
}

/// Events kept in memory, for tests and reports.
#[derive(Default)]
pub struct RecordingSink(pub Mutex<Vec<BuildKitEvent>>);

impl RecordingSink {
    /// Every event so far.
    pub fn events(&self) -> Vec<BuildKitEvent> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

impl EventSink for RecordingSink {
    fn emit(&self, event: BuildKitEvent) {
        if let Ok(mut v) = self.0.lock() {
            v.push(event);
        }
    }
}

/// Every event to both sinks, in order.
pub struct Both(pub Arc<dyn EventSink>, pub Arc<dyn EventSink>);

impl EventSink for Both {
    fn emit(&self, event: BuildKitEvent) {
        self.0.emit(event.clone());
        self.1.emit(event);
    }
}

/// Events dropped.
pub struct NoSink;

impl EventSink for NoSink {
    fn emit(&self, _: BuildKitEvent) {}
}
