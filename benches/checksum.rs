//! What the rows' checksum costs (`io::checksum`): XXH3-128 over a 256 MiB NPY map in memory,
//! reading the same file through a 1 MiB buffer (from the page cache: the cheapest a check can
//! be), and `io::check_table` (the read and the checksum, as `table`, `merge`, `--resume` and
//! `verify` do it). The ratio check/read is the checksum's cost beside reading the file.
//! Run: `cargo bench --bench checksum`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flapsweep::io::sidecar::BackendInfo;
use flapsweep::io::{check_table, checksum, npy_header, Dtype, Sidecar};
use std::io::{Read, Write};

const BYTES: usize = 256 << 20;

fn bench(c: &mut Criterion) {
    let spec = flapsweep::spec::Spec::hover_map();
    let cpu = BackendInfo::Cpu {
        precision: "f32".into(),
    };
    let mut side = Sidecar::new(&spec, cpu, Dtype::F32, None, None);
    let cols = side.columns.len();
    let rows = (BYTES / (cols * 4)) as u64;
    side.rows = rows;
    let mut x = 0x9e3779b97f4a7c15u64;
    let body: Vec<u8> = (0..rows as usize * cols)
        .flat_map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            ((x >> 40) as f32 * 1e-6).to_le_bytes()
        })
        .collect();
    side.rows_checksum = Some(checksum::of(&body));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.npy");
    let mut f = std::fs::File::create(&path).unwrap();
    f.write_all(&npy_header(Dtype::F32, rows, cols)).unwrap();
    f.write_all(&body).unwrap();
    drop(f);
    let len = std::fs::metadata(&path).unwrap().len();

    let mut g = c.benchmark_group("checksum");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(body.len() as u64));
    g.bench_function("xxh3-128 in memory, 256 MiB", |b| {
        b.iter(|| checksum::of(&body))
    });
    g.throughput(Throughput::Bytes(len));
    g.bench_function("read the file, 256 MiB", |b| {
        let mut buf = vec![0u8; 1 << 20];
        b.iter(|| {
            let mut f = std::fs::File::open(&path).unwrap();
            let mut n = 0usize;
            loop {
                let k = f.read(&mut buf).unwrap();
                if k == 0 {
                    break;
                }
                n += k;
            }
            n
        })
    });
    g.bench_function("check_table (read + checksum), 256 MiB", |b| {
        b.iter(|| check_table(&path, &side).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
