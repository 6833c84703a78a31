"""manifests/sim.yaml as processes: the world, the vehicle controller, the bridge, the map path
source and the LIDAR chain (sim scans -> SICK emulator on a pty -> the hal.sick driver node ->
the LIDAR Road detector), ending with the scorecard, the detector's line included. The cameras are covered by test_camera_backend; they are left out
here (an overlay removes them) to keep the test light."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from hal.sim.poselog import read_true_poses
from tests.conftest import REPO, free_port


def test_sim_manifest_drives_and_scores(tmp_path: Path, shared_data: Path) -> None:
    scen = tmp_path / "short.yaml"
    text = (REPO / "scenarios" / "plumbrook.yaml").read_text()
    scen.write_text(text.replace("../../shared/data/rndf/", f"{shared_data}/rndf/")
                    .replace("duration: 80.0", "duration: 8.0").replace("name: plumbrook", "name: short"))
    udp_vc, udp_bridge = free_port(), free_port()
    link = tmp_path / "lms"
    out = tmp_path / "out"
    cams = "\n".join(f"  - {{name: camera_{c}, remove: true}}" for c in
                     ("front_left", "front_center", "front_right", "side_left", "side_right"))
    overlay = tmp_path / "sim_test.yaml"
    overlay.write_text(f"""include: {REPO / 'manifests' / 'sim.yaml'}
session: simtest{udp_vc}
modules:
  - {{name: sim_world, params: {{scenario: {scen}, out_dir: {out}}}}}
  - {{name: sim_vehicle, params: {{scenario: {scen}, listen: "127.0.0.1:{udp_vc}", send_to: "127.0.0.1:{udp_bridge}"}}}}
  - {{name: vehicle_bridge, params: {{listen: "127.0.0.1:{udp_bridge}", controller: "127.0.0.1:{udp_vc}"}}}}
  - {{name: map_path, params: {{scenario: {scen}}}}}
  - {{name: sim_lidar, params: {{scenario: {scen}, link: {link}}}}}
  - {{name: sick_road, params: {{port: {link}}}}}
  - {{name: lidar_road, entry: "modules.lidar_road.node:LidarRoadNode", computer: sim,
     params: {{lidar: road, calibration: {REPO / 'manifests' / 'calib' / 'sim' / 'lidar_road.yaml'}}}}}
{cams}
recorders:
  - {{computer: sim, dir: {out / 'logs'}}}
""")
    r = subprocess.run([sys.executable, "-m", "dexlaunch", "up", str(overlay), "--duration", "15", "--plain",
                        "--listen", f"tcp/127.0.0.1:{free_port()}", "--log-dir", str(tmp_path / "mlogs")],
                       capture_output=True, text=True, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    card = json.loads((out / "short.eval.json").read_text())
    assert card["distance_m"] > 20.0  # the car drove the map path
    assert card["first_exit_s"] is not None  # and, following the raw map, left its lane
    assert '"scorecard": "short"' in r.stdout
    # The LIDAR detector's reports reached the world node and were scored against the truth.
    lidar = card["detectors"]["lidar_road@road"]
    assert lidar["frames"] >= 5, lidar
    assert "DETECTOR lidar_road@road:" in r.stdout
    logs = sorted((out / "logs").rglob("*.mcap"))
    assert logs, "the recorder wrote no file"
    assert len(read_true_poses(logs[0])) > 100
    from mcap.reader import make_reader

    with open(logs[0], "rb") as f:
        topics = {ch.topic for ch in make_reader(f).get_summary().channels.values()}
    assert "dex/lidar/road/scan" in topics  # the SICK driver node published the sim scans
    assert "dex/vehicle/breadcrumbs" in topics and "dex/vehicle/state" in topics
    assert "dex/truth/lanes" in topics
    # `dexlaunch eval` scores the recorded run, the detector's reports included.
    ev = subprocess.run([sys.executable, "-m", "dexlaunch", "eval", str(logs[0]), "--scenario", str(scen),
                         "--plot", str(tmp_path / "e.png"), "--json", str(tmp_path / "e.json")],
                        capture_output=True, text=True, timeout=120, cwd=REPO)
    assert ev.returncode == 0, ev.stderr
    scored = json.loads(ev.stdout.splitlines()[0])["detectors"]["lidar_road@road"]
    assert scored["frames"] >= 5 and "DETECTOR lidar_road@road:" in ev.stdout, ev.stdout
