//! The controller state every connection shares: one arm, one set of units, one commander.
//! It turns one decoded message from one client into the status text to send back.

use crcl::{
    CommandInstance, CommandState, CommandStatus, CrclCommand, CrclHandler, CrclStatus,
    JointStatuses, LengthUnit, Units,
};

use super::commander::{ClientId, Commander, REFUSED};
use super::handler::SimHandler;
use crate::cell::SimCell;

/// What one connection remembers between its messages.
#[derive(Debug, Default)]
pub struct ClientView {
    /// The CommandID of this client's last command when it was refused (another client
    /// commands the arm): its status reports that refusal until it commands again.
    refused: Option<i64>,
}

/// Controller state shared by every connection.
pub struct Controller {
    handler: SimHandler,
    units: Units,
    status_id: i64,
    /// The arm's failure has been reported; from now on it answers nothing.
    failure_reported: bool,
    commander: Commander,
}

impl Controller {
    /// A controller for this cell, in SI units, commanded by nobody yet.
    pub fn new(cell: SimCell) -> Controller {
        Controller {
            handler: SimHandler::new(cell),
            units: Units::si(),
            status_id: 0,
            failure_reported: false,
            commander: Commander::default(),
        }
    }

    /// Whether `client` commands the arm.
    pub fn commands(&self, client: ClientId) -> bool {
        self.commander.holds(client)
    }

    /// `client` has disconnected.
    pub fn release(&mut self, client: ClientId) {
        self.commander.release(client);
    }

    /// Handle one message of `client`; the status text to send back, if any.
    pub fn dispatch(
        &mut self,
        client: ClientId,
        view: &mut ClientView,
        instance: CommandInstance,
    ) -> Option<String> {
        if self.failure_reported {
            return None;
        }
        if instance.command.body == CrclCommand::GetStatus {
            return Some(self.status(view));
        }
        self.command(client, view, instance);
        None
    }

    fn command(&mut self, client: ClientId, view: &mut ClientView, mut instance: CommandInstance) {
        if !self.commander.claim(client) {
            tracing::info!(
                client = client.0,
                id = instance.command.id,
                "refusing a CRCL command: another client commands the arm"
            );
            view.refused = Some(instance.command.id);
            return;
        }
        view.refused = None;
        self.units.command_to_si(&mut instance.command.body);
        self.handler.command(instance);
    }

    fn status(&mut self, view: &ClientView) -> String {
        let mut status = self.handler.status();
        match view.refused {
            Some(id) => status.command_status = refusal(id),
            // Only a status that reports the failure counts as having reported it.
            None if self.handler.silent() => self.failure_reported = true,
            None => {}
        }
        self.status_id += 1;
        status.command_status.status_id = self.status_id;
        let si_joints = status.joint_statuses.clone();
        self.units.status_from_si(&mut status);
        restore_linear_joints(&mut status, si_joints, self.units.length);
        crcl::encode_status(&status)
    }
}

/// The command status of a command refused because another client commands the arm.
fn refusal(id: i64) -> CommandStatus {
    CommandStatus {
        command_id: id,
        command_state: CommandState::Error,
        state_description: Some(REFUSED.into()),
        ..CommandStatus::default()
    }
}

/// Joints 1-3 of the gantry are linear: report them in length units, not angle units.
fn restore_linear_joints(status: &mut CrclStatus, si: Option<JointStatuses>, length: LengthUnit) {
    let (Some(out), Some(si)) = (&mut status.joint_statuses, si) else {
        return;
    };
    let per = crcl::units::metres_per(length);
    for (o, s) in out.joints.iter_mut().zip(si.joints).take(3) {
        o.joint_position = s.joint_position.map(|m| m / per);
    }
}
