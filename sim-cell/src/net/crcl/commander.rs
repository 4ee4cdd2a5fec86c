//! Which client commands the arm. As on a robot controller, one client at a time does: the
//! first connection to send a command, until it disconnects. Every other connection gets
//! status only, and a command it sends is refused with `CRCL_Error`.

/// A connection's number, telling the server's clients apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClientId(pub u64);

/// The StateDescription of a command refused because another client commands the arm.
pub const REFUSED: &str = "refused: another client commands the arm; this connection gets \
                           status only until that client disconnects";

/// The client commanding the arm, if any.
#[derive(Debug, Default)]
pub struct Commander {
    holder: Option<ClientId>,
}

impl Commander {
    /// Whether `client` may command: it holds the arm, or takes it because nobody does.
    pub fn claim(&mut self, client: ClientId) -> bool {
        match self.holder {
            None => {
                tracing::debug!(client = client.0, "a CRCL client commands the arm");
                self.holder = Some(client);
                true
            }
            Some(holder) => holder == client,
        }
    }

    /// Whether `client` commands the arm now.
    pub fn holds(&self, client: ClientId) -> bool {
        self.holder == Some(client)
    }

    /// `client` has disconnected: the arm is free for the next client to command.
    pub fn release(&mut self, client: ClientId) {
        if self.holds(client) {
            tracing::debug!(client = client.0, "the commanding CRCL client left");
            self.holder = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_to_command_holds_the_arm_until_it_leaves() {
        let (a, b) = (ClientId(1), ClientId(2));
        let mut arm = Commander::default();
        assert!(arm.claim(a));
        assert!(!arm.claim(b));
        assert!(arm.claim(a));
        arm.release(b);
        assert!(arm.holds(a));
        arm.release(a);
        assert!(arm.claim(b));
        assert!(!arm.claim(a));
    }
}
