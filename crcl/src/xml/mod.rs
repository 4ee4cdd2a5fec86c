//! The XML codec: CRCLCommandInstance, CRCLProgram and CRCLStatus documents.
//!
//! Hand-written over quick-xml rather than serde: the abstract elements (`CRCLCommand`,
//! `MiddleCommand`, `TransSpeed`, `GripperStatus`, ...) are chosen by `xsi:type`, and XSD
//! sequences fix element order, both of which read more plainly as explicit code.

mod decode;
mod encode;
mod tree;
mod value;

use decode::{Decode, decode_command};
use encode::{Writer, encode_command};
use tree::{Cursor, Node};

pub use tree::MAX_DEPTH;
pub use value::XmlValue;

use crate::error::{DecodeError, EncodeError};
use crate::types::{CommandInstance, CrclStatus, Program};

/// Any of the three CRCL document types, as read off the wire.
#[derive(Debug, Clone, PartialEq)]
#[expect(
    clippy::large_enum_variant,
    reason = "one value per decoded document, matched at once; boxing would only add an allocation"
)]
pub enum Document {
    /// A `CRCLCommandInstance`.
    Command(CommandInstance),
    /// A `CRCLProgram`.
    Program(Program),
    /// A `CRCLStatus`.
    Status(CrclStatus),
}

impl Document {
    /// The root element name of this kind of document.
    pub fn kind(&self) -> &'static str {
        match self {
            Document::Command(_) => "CRCLCommandInstance",
            Document::Program(_) => "CRCLProgram",
            Document::Status(_) => "CRCLStatus",
        }
    }
}

/// Write a `CRCLCommandInstance` document.
pub fn encode_command_instance(instance: &CommandInstance) -> String {
    let mut w = Writer::new();
    w.root("CRCLCommandInstance");
    w.name(&instance.name);
    encode_command(&mut w, "CRCLCommand", &instance.command, true);
    w.opt_val("ProgramFile", &instance.program_file);
    w.opt_val("ProgramIndex", &instance.program_index);
    w.opt_val("ProgramLength", &instance.program_length);
    w.close("CRCLCommandInstance");
    w.finish()
}

/// Write a `CRCLProgram` document; fails when a slot holds a command the schema forbids there.
pub fn encode_program(program: &Program) -> Result<String, EncodeError> {
    check_program(program)?;
    let mut w = Writer::new();
    w.root("CRCLProgram");
    w.name(&program.name);
    encode_command(&mut w, "InitCanon", &program.init_canon, false);
    for cmd in &program.middle_commands {
        encode_command(&mut w, "MiddleCommand", cmd, true);
    }
    encode_command(&mut w, "EndCanon", &program.end_canon, false);
    w.close("CRCLProgram");
    Ok(w.finish())
}

/// InitCanon first, EndCanon last, neither in between.
fn check_program(program: &Program) -> Result<(), EncodeError> {
    use crate::types::CrclCommand::{EndCanon, InitCanon};
    let shape = |slot: String, found: &crate::types::CrclCommand| EncodeError::ProgramShape {
        slot,
        found: found.type_name(),
    };
    if program.init_canon.body != InitCanon {
        return Err(shape("InitCanon".into(), &program.init_canon.body));
    }
    if program.end_canon.body != EndCanon {
        return Err(shape("EndCanon".into(), &program.end_canon.body));
    }
    match program
        .middle_commands
        .iter()
        .position(|c| !c.body.is_middle())
    {
        Some(i) => Err(shape(
            format!("MiddleCommand[{i}]"),
            &program.middle_commands[i].body,
        )),
        None => Ok(()),
    }
}

/// Write a `CRCLStatus` document.
pub fn encode_status(status: &CrclStatus) -> String {
    let mut w = Writer::new();
    w.root("CRCLStatus");
    status.encode_children(&mut w);
    w.close("CRCLStatus");
    w.finish()
}

impl CrclStatus {
    fn encode_children(&self, w: &mut Writer) {
        w.name(&self.name);
        w.elem("CommandStatus", &self.command_status);
        w.opt_elem("JointStatuses", &self.joint_statuses);
        w.opt_elem("PoseStatus", &self.pose_status);
        w.opt_elem("GripperStatus", &self.gripper_status);
        w.opt_elem("SettingsStatus", &self.settings_status);
        w.opt_elem("SensorStatuses", &self.sensor_statuses);
        w.opt_elem("GuardsStatuses", &self.guards_statuses);
    }
}

/// Write any CRCL document.
pub fn encode_document(doc: &Document) -> Result<String, EncodeError> {
    match doc {
        Document::Command(c) => Ok(encode_command_instance(c)),
        Document::Program(p) => encode_program(p),
        Document::Status(s) => Ok(encode_status(s)),
    }
}

/// Read a `CRCLCommandInstance` document.
pub fn decode_command_instance(text: &str) -> Result<CommandInstance, DecodeError> {
    let root = root(text, "CRCLCommandInstance")?;
    command_instance(&root)
}

/// Read a `CRCLProgram` document.
pub fn decode_program(text: &str) -> Result<Program, DecodeError> {
    let root = root(text, "CRCLProgram")?;
    program(&root)
}

/// Read a `CRCLStatus` document.
pub fn decode_status(text: &str) -> Result<CrclStatus, DecodeError> {
    let root = root(text, "CRCLStatus")?;
    status(&root)
}

/// Read any CRCL document, choosing by its root element.
pub fn decode_document(text: &str) -> Result<Document, DecodeError> {
    let root = tree::parse(text)?;
    match root.name.as_str() {
        "CRCLCommandInstance" => command_instance(&root).map(Document::Command),
        "CRCLProgram" => program(&root).map(Document::Program),
        "CRCLStatus" => status(&root).map(Document::Status),
        _ => Err(DecodeError::WrongRoot {
            expected: "CRCLCommandInstance, CRCLProgram or CRCLStatus",
            found: root.name,
        }),
    }
}

fn root(text: &str, expected: &'static str) -> Result<Node, DecodeError> {
    let root = tree::parse(text)?;
    if root.name != expected {
        return Err(DecodeError::WrongRoot {
            expected,
            found: root.name,
        });
    }
    Ok(root)
}

fn command_instance(root: &Node) -> Result<CommandInstance, DecodeError> {
    let mut c = Cursor::new(root, "");
    let name = c.name()?;
    let node = c.req_node("CRCLCommand")?;
    let command = decode_command(&c, node, None)?;
    let instance = CommandInstance {
        name,
        command,
        program_file: c.opt_val("ProgramFile")?,
        program_index: c.opt_val("ProgramIndex")?,
        program_length: c.opt_val("ProgramLength")?,
    };
    c.end()?;
    Ok(instance)
}

fn program(root: &Node) -> Result<Program, DecodeError> {
    let mut c = Cursor::new(root, "");
    let name = c.name()?;
    let init = c.req_node("InitCanon")?;
    let init_canon = decode_command(&c, init, Some("InitCanonType"))?;
    let middle_commands = c
        .many_nodes("MiddleCommand")
        .into_iter()
        .map(|n| decode_middle(&c, n))
        .collect::<Result<_, _>>()?;
    let end = c.req_node("EndCanon")?;
    let end_canon = decode_command(&c, end, Some("EndCanonType"))?;
    c.end()?;
    Ok(Program {
        name,
        init_canon,
        middle_commands,
        end_canon,
    })
}

/// A MiddleCommand may be any command but InitCanon and EndCanon.
fn decode_middle(c: &Cursor<'_>, node: &Node) -> Result<crate::types::Command, DecodeError> {
    let cmd = decode_command(c, node, None)?;
    if !cmd.body.is_middle() {
        return Err(DecodeError::BadType {
            path: format!("{}/MiddleCommand", c.path),
            found: cmd.body.type_name().to_owned(),
            expected: "a MiddleCommandType subtype".into(),
        });
    }
    Ok(cmd)
}

fn status(root: &Node) -> Result<CrclStatus, DecodeError> {
    let mut c = Cursor::new(root, "");
    let s = CrclStatus::decode(&mut c)?;
    c.end()?;
    Ok(s)
}
