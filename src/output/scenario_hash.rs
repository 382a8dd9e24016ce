//! Scenario hash (conventions.md §7): "sha256:" + hex SHA-256 of the canonical JSON of the fully
//! resolved set-up (keys sorted, no whitespace, shortest round-trip floats). Seeds, realisation
//! ranges, thread counts and output paths are not part of it.

use sha2::{Digest, Sha256};

/// Canonical JSON of a serialisable, fully resolved set-up.
pub fn canonical_json<T: serde::Serialize>(resolved: &T) -> String {
    // serde_json's Map is a BTreeMap (no `preserve_order` feature): keys come out sorted.
    let value = serde_json::to_value(resolved).expect("set-ups serialise to JSON");
    serde_json::to_string(&value).expect("a JSON value serialises")
}

/// `sha256:<64 hex>` of `canonical_json`.
pub fn scenario_hash(canonical_json: &str) -> String {
    let digest = Sha256::digest(canonical_json.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("sha256:{hex}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_sorted_and_hash_is_stable() {
        #[derive(serde::Serialize)]
        struct S {
            zeta: f64,
            alpha: u32,
        }
        let j = canonical_json(&S {
            zeta: 0.1,
            alpha: 3,
        });
        assert_eq!(j, r#"{"alpha":3,"zeta":0.1}"#);
        let h = scenario_hash(&j);
        assert!(h.starts_with("sha256:") && h.len() == 71);
        assert_eq!(
            scenario_hash("abc"),
            "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
