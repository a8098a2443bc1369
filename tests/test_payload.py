@pytest.mark.slow
def test_payload_pickup_matches_its_golden_and_acceptance(tmp_path):
    """The shipped flagship scenario (hiab033_arm, 2 runs x 10 s) against tests/golden/payload_pickup."""
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(REPO / "variants" / "hiab033_arm.yaml"),
                             "--scenario", "payload_pickup", "-o", str(tmp_path / "out"), "--check"], cwd=REPO,
                            capture_output=True, text=True, timeout=1800)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "matches" in result.stdout and (tmp_path / "out" / "payload.png").is_file()
