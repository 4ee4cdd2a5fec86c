//! The fleet CA and the certificates it issues (rcgen): one per identity, its identity in
//! the subject CN, usable for both ends of a mutual-TLS link.

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};

use crate::{Identity, TrustError};

/// The names every certificate is valid for, beside `--host` ones: a router on this host is
/// reached at these.
pub const LOCAL_NAMES: [&str; 2] = ["localhost", "127.0.0.1"];

/// The CA's parameters: rebuilt the same from the fleet's name whenever the CA issues, so
/// that its subject (the issuer of every certificate) never drifts.
fn ca_params(fleet: &str) -> CertificateParams {
    let mut params = CertificateParams::default();
    params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    params
        .distinguished_name
        .push(DnType::CommonName, format!("kitfleet fleet {fleet} CA"));
    params
        .distinguished_name
        .push(DnType::OrganizationName, "kitfleet");
    params.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    params
}

/// A new CA for `fleet`: its certificate (PEM) and key (PEM).
pub fn new_ca(fleet: &str) -> Result<(String, String), TrustError> {
    let key = KeyPair::generate().map_err(|e| TrustError::crypto("generating the CA key", e))?;
    let cert = ca_params(fleet)
        .self_signed(&key)
        .map_err(|e| TrustError::crypto("making the CA certificate", e))?;
    Ok((cert.pem(), key.serialize_pem()))
}

/// A certificate (PEM) and key (PEM) for `identity`, issued by the CA whose key is
/// `ca_key_pem`, valid for [`LOCAL_NAMES`] and `hosts`.
pub fn issue(
    fleet: &str,
    ca_key_pem: &str,
    identity: &Identity,
    hosts: &[String],
) -> Result<(String, String), TrustError> {
    let what = |w: &str| format!("{w} for {identity}");
    let ca_key =
        KeyPair::from_pem(ca_key_pem).map_err(|e| TrustError::crypto("reading the CA key", e))?;
    let issuer = Issuer::new(ca_params(fleet), ca_key);
    let names: Vec<String> = LOCAL_NAMES
        .iter()
        .map(|s| s.to_string())
        .chain(hosts.iter().cloned())
        .collect();
    let mut params = CertificateParams::new(names)
        .map_err(|e| TrustError::crypto(what("naming the certificate"), e))?;
    params
        .distinguished_name
        .push(DnType::CommonName, identity.to_string());
    params
        .distinguished_name
        .push(DnType::OrganizationName, "kitfleet");
    params.use_authority_key_identifier_extension = true;
    params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    params.extended_key_usages = vec![
        ExtendedKeyUsagePurpose::ServerAuth,
        ExtendedKeyUsagePurpose::ClientAuth,
    ];
    let key = KeyPair::generate().map_err(|e| TrustError::crypto(what("generating a key"), e))?;
    let cert = params
        .signed_by(&key, &issuer)
        .map_err(|e| TrustError::crypto(what("issuing a certificate"), e))?;
    Ok((cert.pem(), key.serialize_pem()))
}
