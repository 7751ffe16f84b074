//! The generic CSV drive: a simulated drive written and read back is identical (times exact to the ns,
//! numbers in shortest round-trip form), and a hand-written folder with optional columns empty reads.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::drive::csv_io::{read_drive, write_drive};
use cosim::sim::{Profile, SimConfig, simulate};

#[test]
fn simulated_drive_round_trips() {
    let d = simulate(&Profile::thesis(), &SimConfig::default(), 5);
    let dir = std::env::temp_dir().join(format!("cosim-rt-{}", std::process::id()));
    write_drive(&d, &dir).unwrap();
    let back = read_drive(&dir).unwrap();
    assert_eq!(back.meta, d.meta);
    assert_eq!(back.imu, d.imu);
    assert_eq!(back.wheels, d.wheels);
    assert_eq!(back.yaw_rate, d.yaw_rate);
    assert_eq!(back.mag, d.mag);
    assert_eq!(back.gnss, d.gnss);
    assert_eq!(back.truth, d.truth);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn optional_columns_and_extra_columns() {
    let dir = std::env::temp_dir().join(format!("cosim-opt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("drive.toml"), "name = \"x\"\n[imu]\nto_vehicle = [[1,0,0],[0,1,0],[0,0,1]]\n").unwrap();
    std::fs::write(dir.join("imu.csv"), "t_s,gz,gy,gx,az,ay,ax,extra\n0.5,6,5,4,3,2,1,zz\n").unwrap();
    std::fs::write(dir.join("gnss.csv"), "t_s,lat_deg,lon_deg,alt_m,vn_mps,ve_mps,vu_mps,fix\n1.25,1,2,3,,,,\n2,1,2,3,1,2,3,4\n").unwrap();
    std::fs::write(dir.join("wheels.csv"), "t_s,speed_mps\n1,2.5\n").unwrap();
    let d = read_drive(&dir).unwrap();
    assert_eq!(d.imu[0].t_ns, 500_000_000);
    assert_eq!(d.imu[0].accel_mps2, [1.0, 2.0, 3.0]);
    assert_eq!(d.imu[0].gyro_radps, [4.0, 5.0, 6.0]);
    assert_eq!(d.gnss[0].vel_ned_mps, None);
    assert_eq!(d.gnss[0].fix, None);
    assert_eq!(d.gnss[1].vel_ned_mps, Some([1.0, 2.0, -3.0]));
    assert_eq!(d.gnss[1].fix, Some(4));
    assert_eq!(d.wheels[0].speed_mps, Some(2.5));
    assert_eq!(d.wheels[0].wheels_mps, None);
    assert!(d.truth.is_empty());
    // a missing required column is an error naming the file and the column
    std::fs::write(dir.join("imu.csv"), "t_s,ax,ay,az,gx,gy\n0,1,2,3,4,5\n").unwrap();
    let e = read_drive(&dir).unwrap_err().to_string();
    assert!(e.contains("imu.csv") && e.contains("gz"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
