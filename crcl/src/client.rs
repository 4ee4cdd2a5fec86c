//! The client half: sends commands over TCP and polls status until they finish.

use std::time::Duration;

use tokio::io::AsyncWriteExt;
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::{TcpStream, ToSocketAddrs};

use crate::error::CrclError;
use crate::framing::FrameReader;
use crate::types::{
    Command, CommandInstance, CommandState, CommandStatus, CrclCommand, CrclStatus,
};
use crate::xml::{Document, decode_document, encode_command_instance};

/// How long `execute` waits between GetStatus polls unless told otherwise.
pub const DEFAULT_POLL_INTERVAL: Duration = Duration::from_millis(5);

/// A connection to a CRCL server.
#[derive(Debug)]
pub struct CrclClient {
    reader: FrameReader<OwnedReadHalf>,
    writer: OwnedWriteHalf,
    next_id: i64,
    /// GetStatus requests sent whose replies have not been read (a cancelled call leaves some).
    pending_status: usize,
    poll_interval: Duration,
}

impl CrclClient {
    /// Connect to a server, e.g. `("127.0.0.1", crcl::DEFAULT_PORT)`.
    pub async fn connect(addr: impl ToSocketAddrs) -> Result<Self, CrclError> {
        let stream = TcpStream::connect(addr)
            .await
            .map_err(|source| CrclError::Io {
                context: "connecting to the CRCL server".into(),
                source,
            })?;
        // Commands are small and latency matters more than packet count.
        let _ = stream.set_nodelay(true);
        let (read, writer) = stream.into_split();
        Ok(CrclClient {
            reader: FrameReader::new(read),
            writer,
            next_id: 1,
            pending_status: 0,
            poll_interval: DEFAULT_POLL_INTERVAL,
        })
    }

    /// The CommandID the next command will get.
    pub fn next_id(&self) -> i64 {
        self.next_id
    }

    /// Continue numbering from `id` (e.g. after reconnecting to a running controller).
    pub fn set_next_id(&mut self, id: i64) {
        self.next_id = id;
    }

    /// Wait this long between status polls in `execute`.
    pub fn set_poll_interval(&mut self, interval: Duration) {
        self.poll_interval = interval;
    }

    fn fresh_id(&mut self) -> i64 {
        let id = self.next_id;
        self.next_id += 1;
        id
    }

    /// Send a command with a fresh CommandID and return at once with that id.
    /// The server preempts whatever was running.
    pub async fn send(&mut self, body: CrclCommand) -> Result<i64, CrclError> {
        self.send_command(Command::new(0, body)).await
    }

    /// Send a command (its name and guards kept, its id replaced by a fresh one); returns the id.
    pub async fn send_command(&mut self, mut command: Command) -> Result<i64, CrclError> {
        command.id = self.fresh_id();
        let id = command.id;
        self.send_instance(&CommandInstance::new(command)).await?;
        Ok(id)
    }

    /// Send an instance exactly as given.
    pub async fn send_instance(&mut self, instance: &CommandInstance) -> Result<(), CrclError> {
        let text = encode_command_instance(instance);
        self.writer
            .write_all(text.as_bytes())
            .await
            .map_err(|source| CrclError::Io {
                context: "sending a CRCL command".into(),
                source,
            })
    }

    /// Ask for and read the controller's current status.
    pub async fn status(&mut self) -> Result<CrclStatus, CrclError> {
        let id = self.fresh_id();
        let get = CommandInstance::new(Command::new(id, CrclCommand::GetStatus));
        self.send_instance(&get).await?;
        self.pending_status += 1;
        loop {
            let status = self.read_status().await?;
            self.pending_status = self.pending_status.saturating_sub(1);
            if self.pending_status == 0 {
                return Ok(status);
            }
        }
    }

    /// Read the next status document.
    async fn read_status(&mut self) -> Result<CrclStatus, CrclError> {
        let text = self.reader.next_frame().await?.ok_or(CrclError::Closed)?;
        match decode_document(&text)? {
            Document::Status(s) => Ok(s),
            other => Err(CrclError::UnexpectedMessage {
                expected: "CRCLStatus",
                found: other.kind(),
            }),
        }
    }

    /// Send a command with a fresh CommandID and poll until it is Done (`Ok`) or Error
    /// (`CommandFailed` with the StateDescription), or `timeout` passes.
    pub async fn execute(
        &mut self,
        body: CrclCommand,
        timeout: Duration,
    ) -> Result<CommandStatus, CrclError> {
        self.execute_command(Command::new(0, body), timeout).await
    }

    /// Like [`execute`](Self::execute), keeping the command's name and guards.
    pub async fn execute_command(
        &mut self,
        command: Command,
        timeout: Duration,
    ) -> Result<CommandStatus, CrclError> {
        let id = self.send_command(command).await?;
        match tokio::time::timeout(timeout, self.wait_for(id)).await {
            Ok(result) => result,
            Err(_) => Err(CrclError::Timeout { id, timeout }),
        }
    }

    /// Poll until command `id` finishes.
    async fn wait_for(&mut self, id: i64) -> Result<CommandStatus, CrclError> {
        loop {
            let status = self.status().await?.command_status;
            if status.command_id == id {
                match status.command_state {
                    CommandState::Done => return Ok(status),
                    CommandState::Error => {
                        return Err(CrclError::CommandFailed {
                            id,
                            description: status.state_description.unwrap_or_default(),
                        });
                    }
                    CommandState::Working | CommandState::Ready => {}
                }
            }
            tokio::time::sleep(self.poll_interval).await;
        }
    }
}
