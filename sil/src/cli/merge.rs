//! `sil merge`: shard CSVs of `sil sweep --shard K/N` back into the file of the unsharded
//! sweep, byte for byte and in its row order, after checking their manifests.

use crate::cli::sweep::manifest_path;
use crate::cli::{CliError, CliResult};
use csv::{ByteRecord, Reader, Writer};
use sil::studies::shard::{merge_order, Manifest, MergeError};
use std::fs::File;
use std::path::{Path, PathBuf};

/// One shard as given on the command line.
struct Input {
    /// Its CSV.
    csv: PathBuf,
    /// The CSV, open after its header.
    reader: Reader<File>,
    /// Rows read so far.
    read: usize,
}

/// `sil merge --out OUT SHARD…`: each SHARD is a shard's CSV (or its `.manifest.json`).
/// Nothing is left at `out` when the shards do not fit together.
pub fn merge(out: &Path, shards: &[PathBuf]) -> CliResult {
    let mut named = Vec::with_capacity(shards.len());
    let mut inputs = Vec::with_capacity(shards.len());
    for given in shards {
        let csv = csv_of(given);
        let path = manifest_path(&csv);
        let text = std::fs::read_to_string(&path).map_err(|e| CliError::read(&path, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| CliError::manifest(&path, e))?;
        let reader = Reader::from_path(&csv).map_err(|e| CliError::csv_read(&csv, e))?;
        named.push((csv.display().to_string(), m));
        inputs.push(Input {
            csv,
            reader,
            read: 0,
        });
    }
    let order = merge_order(&named)?;
    // The header of the first shard with rows; every other shard with rows must have it.
    let mut header: Option<(usize, ByteRecord)> = None;
    for (i, input) in inputs.iter_mut().enumerate() {
        if named[i].1.rows == 0 {
            continue;
        }
        let h = input
            .reader
            .byte_headers()
            .map_err(|e| CliError::csv_read(&input.csv, e))?
            .clone();
        match &header {
            None => header = Some((i, h)),
            Some((first, f)) if *f != h => {
                return Err(MergeError::Header {
                    file: named[i].0.clone(),
                    first: named[*first].0.clone(),
                }
                .into())
            }
            Some(_) => {}
        }
    }
    let partial = partial_path(out);
    let written = write_merged(&partial, header.map(|h| h.1), &order, &mut inputs, &named);
    match written {
        Ok(rows) => {
            std::fs::rename(&partial, out).map_err(|e| CliError::write(out, e))?;
            println!(
                "{} shards, {rows} rows merged into {}",
                shards.len(),
                out.display()
            );
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

/// The rows of every range in row order into `path`; the number of rows.
fn write_merged(
    path: &Path,
    header: Option<ByteRecord>,
    order: &[(usize, sil::studies::shard::RowRange, usize)],
    inputs: &mut [Input],
    named: &[(String, Manifest)],
) -> Result<usize, CliError> {
    let mut w = Writer::from_path(path).map_err(|e| CliError::csv(path, e))?;
    if let Some(h) = &header {
        w.write_byte_record(h).map_err(|e| CliError::csv(path, e))?;
    }
    let mut record = ByteRecord::new();
    let mut rows = 0;
    for &(i, range, _) in order {
        let input = &mut inputs[i];
        for _ in 0..range.len() {
            let more = input
                .reader
                .read_byte_record(&mut record)
                .map_err(|e| CliError::csv_read(&input.csv, e))?;
            if !more {
                return Err(count_error(input, &named[i]));
            }
            input.read += 1;
            w.write_byte_record(&record)
                .map_err(|e| CliError::csv(path, e))?;
            rows += 1;
        }
    }
    // A shard with more rows than its manifest names.
    for (i, input) in inputs.iter_mut().enumerate() {
        let extra = input.reader.byte_records().count();
        if extra > 0 {
            input.read += extra;
            return Err(count_error(input, &named[i]));
        }
    }
    w.flush().map_err(|e| CliError::write(path, e))?;
    Ok(rows)
}

/// The CSV holds another number of rows than its manifest (counted to its end).
fn count_error(input: &mut Input, named: &(String, Manifest)) -> CliError {
    let rest = input.reader.byte_records().count();
    MergeError::RowCount {
        file: named.0.clone(),
        manifest: named.1.rows,
        csv: input.read + rest,
    }
    .into()
}

/// The CSV of a shard given as its CSV or as its manifest.
fn csv_of(given: &Path) -> PathBuf {
    let s = given.to_string_lossy();
    match s.strip_suffix(".manifest.json") {
        Some(csv) => PathBuf::from(csv),
        None => given.to_owned(),
    }
}

/// Where the merged file is written before it is complete: `out.partial`.
fn partial_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::sweep::sweep;
    use sil::config::Scalar;
    use sil::studies::shard::Shard;

    /// A fresh directory for one test.
    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sil-merge-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const CONFIG: &str = "[sweep]\nscenarios = [2, 21, 31]\nego_kph = [40.0, 60.0]\n\
        impact_pct = [0.0, 50.0]\nconfigurations = [\n\
        { sensor_set = \"min\", system = \"aeb\" },\n\
        { sensor_set = \"mid\", system = \"two_stage\", ttc_threshold_s = 1.25 },\n\
        { sensor_set = \"prem\", system = \"two_stage\", ttc_threshold_s = 1.5 },\n]\n";

    /// The config file, the unsharded sweep's CSV and the CSVs of `n` shards.
    fn shards(d: &Path, config: &str, n: usize) -> (PathBuf, Vec<u8>, Vec<PathBuf>) {
        let cfg = d.join("sweep.toml");
        std::fs::write(&cfg, config).unwrap();
        let whole = d.join("whole.csv");
        sweep(&cfg, &whole, None, Scalar::F32, false, None).unwrap();
        assert!(
            !manifest_path(&whole).exists(),
            "no manifest without --shard"
        );
        let parts = (1..=n)
            .map(|k| {
                let p = d.join(format!("part{k}.csv"));
                sweep(&cfg, &p, Some(Shard { k, n }), Scalar::F32, false, None).unwrap();
                p
            })
            .collect();
        (cfg, std::fs::read(&whole).unwrap(), parts)
    }

    #[test]
    fn merged_shards_are_the_unsharded_sweep_byte_for_byte() {
        let d = dir("same");
        let (_, whole, mut parts) = shards(&d, CONFIG, 5);
        // 3 scenarios (2 car of 5 opponent speeds, 1 bicycle of 5) × 2 × 2 × 3 configurations.
        assert_eq!(
            whole.iter().filter(|&&b| b == b'\n').count(),
            1 + 3 * 5 * 2 * 2 * 3
        );
        parts.reverse();
        let out = d.join("merged.csv");
        merge(&out, &parts).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), whole);
        // Given as manifests, and with more shards than rows of one configuration.
        let (_, whole, parts) = shards(&d, CONFIG, 16);
        let manifests: Vec<PathBuf> = parts.iter().map(|p| manifest_path(p)).collect();
        merge(&out, &manifests).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), whole);
        assert!(!partial_path(&out).exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_empty_sweep_merges_into_an_empty_file() {
        let d = dir("empty");
        let (_, whole, parts) = shards(&d, "[sweep]\nscenarios = [99]\n", 3);
        assert!(whole.is_empty());
        let out = d.join("merged.csv");
        merge(&out, &parts).unwrap();
        assert!(std::fs::read(&out).unwrap().is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn merge_refuses_bad_shards_and_leaves_no_output() {
        let d = dir("bad");
        let (_, _, parts) = shards(&d, CONFIG, 3);
        let out = d.join("merged.csv");
        let refused = |shards: &[PathBuf]| {
            let e = merge(&out, shards).unwrap_err().report();
            assert!(!out.exists() && !partial_path(&out).exists(), "{e}");
            e
        };
        let name = |p: &PathBuf| p.display().to_string();

        let e = refused(&[parts[0].clone(), parts[2].clone()]);
        assert!(e.contains("are in no shard (configuration"), "{e}");
        let e = refused(&[
            parts[0].clone(),
            parts[1].clone(),
            parts[1].clone(),
            parts[2].clone(),
        ]);
        assert!(
            e.contains(&format!("of {} overlap rows", name(&parts[1]))),
            "{e}"
        );

        // A shard of another configuration.
        let other = d.join("other");
        std::fs::create_dir_all(&other).unwrap();
        let (_, _, foreign) = shards(&other, &CONFIG.replace("1.25", "2.0"), 3);
        let e = refused(&[parts[0].clone(), foreign[1].clone(), parts[2].clone()]);
        assert!(
            e.starts_with(&format!(
                "{} is not a shard of the same sweep as {}: configuration hash fnv1a128:",
                name(&foreign[1]),
                name(&parts[0])
            )),
            "{e}"
        );

        // A CSV that lost its last row, and one with a row too many.
        let text = std::fs::read_to_string(&parts[1]).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        std::fs::write(&parts[1], lines[..lines.len() - 1].join("\n") + "\n").unwrap();
        let e = refused(&parts);
        let rows = lines.len() - 1;
        assert_eq!(
            e,
            format!(
                "{} holds {} rows, its manifest {rows}: the shard is incomplete or was changed",
                name(&parts[1]),
                rows - 1
            )
        );
        std::fs::write(&parts[1], text.clone() + lines[1] + "\n").unwrap();
        let e = refused(&parts);
        assert!(
            e.contains(&format!("holds {} rows, its manifest {rows}", rows + 1)),
            "{e}"
        );

        // No manifest.
        std::fs::write(&parts[1], &text).unwrap();
        std::fs::remove_file(manifest_path(&parts[1])).unwrap();
        let e = refused(&parts);
        assert!(
            e.starts_with(&format!("cannot read {}", name(&manifest_path(&parts[1])))),
            "{e}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
