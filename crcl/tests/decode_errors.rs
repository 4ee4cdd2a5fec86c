//! Bad documents give errors that say where and what, and never panic.

use crcl::*;

fn instance(inner: &str) -> String {
    format!(
        "<?xml version=\"1.0\"?><CRCLCommandInstance \
         xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">{inner}</CRCLCommandInstance>"
    )
}

fn err(text: &str) -> String {
    decode_command_instance(text).unwrap_err().to_string()
}

#[test]
fn errors_name_the_path_and_the_problem() {
    let e = err(&instance(
        r#"<CRCLCommand xsi:type="FlyType"><CommandID>1</CommandID></CRCLCommand>"#,
    ));
    assert!(
        e.contains("CRCLCommand[FlyType]") && e.contains("\"FlyType\""),
        "{e}"
    );

    let e = err(&instance(
        r#"<CRCLCommand xsi:type="DwellType"><CommandID>1</CommandID><DwellTime>1e</DwellTime></CRCLCommand>"#,
    ));
    assert!(e.contains("DwellTime") && e.contains("xs:double"), "{e}");

    let e = err(&instance(
        r#"<CRCLCommand xsi:type="DwellType"><DwellTime>1</DwellTime><CommandID>1</CommandID></CRCLCommand>"#,
    ));
    assert!(e.contains("missing element <CommandID>"), "{e}");

    let e = err(&instance(
        r#"<CRCLCommand xsi:type="InitCanonType"><CommandID>1</CommandID><Extra/></CRCLCommand>"#,
    ));
    assert!(e.contains("unexpected element <Extra>"), "{e}");

    let e = err(&instance(
        r#"<CRCLCommand><CommandID>1</CommandID></CRCLCommand>"#,
    ));
    assert!(e.contains("xsi:type \"\""), "{e}");

    let e = err("<CRCLStatus/>");
    assert!(
        e.contains("expected root element <CRCLCommandInstance>"),
        "{e}"
    );

    let e = err("<CRCLCommandInstance><CRCLCommand>");
    assert!(e.starts_with("not well-formed XML"), "{e}");

    let e = err(&instance(
        r#"<CRCLCommand xsi:type="SetLengthUnitsType"><CommandID>1</CommandID><UnitName>furlong</UnitName></CRCLCommand>"#,
    ));
    assert!(e.contains("LengthUnitEnumType"), "{e}");
}

#[test]
fn entities_and_whitespace_in_values() {
    let text = instance(
        r#"<CRCLCommand xsi:type="MessageType"><CommandID> 7 </CommandID><Message>a &amp; b &#x3C; c</Message></CRCLCommand>"#,
    );
    let i = decode_command_instance(&text).unwrap();
    assert_eq!(i.command.id, 7);
    assert_eq!(
        i.command.body,
        CrclCommand::Message {
            message: "a & b < c".into()
        }
    );
}

#[test]
fn exponents_and_special_values_read_and_write_without_exponents() {
    let text = instance(
        r#"<CRCLCommand xsi:type="DwellType"><CommandID>1</CommandID><DwellTime>1.5E-5</DwellTime></CRCLCommand>"#,
    );
    let i = decode_command_instance(&text).unwrap();
    let out = encode_command_instance(&i);
    assert!(out.contains("<DwellTime>0.000015</DwellTime>"), "{out}");
}

#[test]
fn a_message_nested_100_000_deep_is_framed_then_refused_as_too_deep() {
    let depth = 100_000;
    let text = format!(
        "<CRCLCommandInstance><CRCLCommand xsi:type=\"DwellType\">{}{}</CRCLCommand></CRCLCommandInstance>",
        "<Name>".repeat(depth),
        "</Name>".repeat(depth)
    );
    let mut frames = FrameDecoder::new();
    frames.push(text.as_bytes());
    let framed = frames.next_frame().expect("one whole document").unwrap();
    let e = decode_document(&framed).unwrap_err();
    // The root and CRCLCommand are levels 1 and 2: the first Name past the limit is the
    // (MAX_DEPTH - 1)th.
    let position = text.find("<Name>").unwrap() + (xml::MAX_DEPTH - 2) * "<Name>".len();
    assert_eq!(
        e,
        DecodeError::TooDeep {
            limit: xml::MAX_DEPTH,
            position: position as u64
        }
    );
    assert_eq!(
        e.to_string(),
        format!("elements nest deeper than 256 levels at byte {position}")
    );
    // Every document kind goes through the same tree builder.
    assert!(matches!(
        decode_status(&framed),
        Err(DecodeError::TooDeep { .. })
    ));
}
