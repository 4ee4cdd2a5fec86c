//! The server half: accepts CRCL clients over TCP and drives a [`CrclHandler`].

use crate::types::{CommandInstance, CrclStatus};

/// What a controller (the simulator, or a bridge to a real robot) implements to be served.
///
/// The server calls these from its connection tasks with the handler locked, so both must
/// return promptly: `command` starts the command and returns; progress shows in `status`.
/// Commands arrive already converted to SI units (metre, radian) by the server's
/// `Units` state; the status is converted back to the client's units.
///
/// Semantics the handler must keep: a new command preempts the running one (the running one
/// is abandoned, and the status reports the new CommandID); a failed command is reported as
/// `CRCL_Error` with a `StateDescription`, never by dropping the connection. GetStatus is
/// answered by the server itself and never reaches `command`.
pub trait CrclHandler: Send + 'static {
    /// Start executing this command; the status must report its CommandID from now on.
    fn command(&mut self, instance: CommandInstance);
    /// The current status, in SI units; the server overwrites `StatusID` with its own counter.
    fn status(&mut self) -> CrclStatus;
}
