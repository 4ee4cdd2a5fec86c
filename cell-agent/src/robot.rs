//! The robot side of the basis set: CRCL over TCP. Each command is sent and polled until
//! CRCL_Done; its record (command, id, final state, StateDescription, duration) goes into the
//! action's event.

use std::time::{Duration, Instant};

use crcl::{CrclClient, CrclCommand, CrclError, GripperKind};
use wire::msg::{CrclCommandRecord, CrclCommandState};

use crate::state::RobotReport;
use crate::vision::isometry_of_crcl;

/// A CRCL command that did not reach CRCL_Done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{command} (CommandID {id}) failed: {description}")]
pub struct CommandFailure {
    /// The command's type name, e.g. `MoveToType`.
    pub command: String,
    /// Its CommandID.
    pub id: i64,
    /// The controller's StateDescription, or what went wrong on the way.
    pub description: String,
    /// Whether the controller itself reported CRCL_Error (an arm fault), rather than the link.
    pub controller_error: bool,
}

/// The cell's robot controller.
pub struct Robot {
    client: CrclClient,
    addr: String,
    timeout: Duration,
}

impl Robot {
    /// Connect to the controller at `addr` (`HOST:PORT`); each command may take `timeout`.
    pub async fn connect(addr: &str, timeout: Duration) -> Result<Robot, CrclError> {
        Ok(Robot {
            client: CrclClient::connect(addr).await?,
            addr: addr.to_string(),
            timeout,
        })
    }

    /// Whether a failure is the link's, which a new connection may cure: the controller closed
    /// it (an idle timeout while the cell waited for work, a restart) or the socket failed. An
    /// arm fault or a controller that went silent is not.
    fn link_lost(e: &CrclError) -> bool {
        matches!(e, CrclError::Closed | CrclError::Io { .. })
    }

    /// Connect again to the same controller.
    async fn reconnect(&mut self) -> Result<(), CrclError> {
        tracing::info!(addr = %self.addr, "CRCL link lost; connecting again");
        self.client = CrclClient::connect(&self.addr).await?;
        Ok(())
    }

    /// Send one command and wait for it to finish.
    pub async fn run(
        &mut self,
        body: CrclCommand,
    ) -> (CrclCommandRecord, Result<(), CommandFailure>) {
        let command = body.type_name().to_string();
        let id = self.client.next_id();
        let start = Instant::now();
        let mut result = self.client.execute(body.clone(), self.timeout).await;
        if let Err(e) = &result
            && Self::link_lost(e)
            && self.reconnect().await.is_ok()
        {
            result = self.client.execute(body, self.timeout).await;
        }
        let duration_us = start.elapsed().as_micros() as u64;
        let (state, description, outcome) = match result {
            Ok(s) => (
                CrclCommandState::Done,
                s.state_description.unwrap_or_default(),
                Ok(()),
            ),
            Err(e) => {
                let (desc, controller_error) = match &e {
                    CrclError::CommandFailed { description, .. } => (description.clone(), true),
                    other => (other.to_string(), false),
                };
                (
                    CrclCommandState::Error,
                    desc.clone(),
                    Err(CommandFailure {
                        command: command.clone(),
                        id,
                        description: desc,
                        controller_error,
                    }),
                )
            }
        };
        let record = CrclCommandRecord {
            command,
            command_id: id.max(0) as u64,
            final_state: state as i32,
            state_description: description,
            duration_us,
        };
        (record, outcome)
    }

    /// One CRCLStatus, within the command timeout.
    async fn status(&mut self) -> Result<crcl::CrclStatus, CrclError> {
        tokio::time::timeout(self.timeout, self.client.status())
            .await
            .map_err(|_| CrclError::Timeout {
                id: 0,
                timeout: self.timeout,
            })?
    }

    /// The robot as the controller reports it: PoseStatus and GripperStatus.
    pub async fn report(&mut self) -> Result<RobotReport, CrclError> {
        let status = match self.status().await {
            Err(e) if Self::link_lost(&e) => {
                self.reconnect().await?;
                self.status().await?
            }
            other => other?,
        };
        let tool = status
            .pose_status
            .as_ref()
            .map(|p| isometry_of_crcl(&p.pose))
            .unwrap_or_else(nalgebra::Isometry3::identity);
        let gripper = status.gripper_status.as_ref();
        Ok(RobotReport {
            tool,
            effector: gripper.map(|g| g.gripper_name.clone()),
            vacuum: gripper.is_some_and(|g| matches!(g.kind, GripperKind::Vacuum { .. })),
            holding: gripper.and_then(|g| g.holding_object).unwrap_or(false),
        })
    }
}
