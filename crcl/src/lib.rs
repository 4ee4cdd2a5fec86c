//! NIST CRCL command and status types, an XSD-conformant XML codec, stream framing and TCP halves.
