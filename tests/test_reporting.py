"""The report's verdict against the paper's figures."""


def test_paper_level_line():
    from sb3_mat.reporting import paper_level_line

    row = {"policy": "MAT", "fairness_ue": 0.86, "fairness_load": 0.99, "energy_ratio_to_random": 0.74}
    assert paper_level_line(row, 3) == (
        "MAT at the paper's level? f^e 0.860 >= 0.85: yes; f^u 0.990 >= 0.98: yes; energy / RANDOM 0.740 <= 0.70: no."
    )
    assert "f^e 0.860 >= 0.90: no" in paper_level_line(row, 4)
    assert "energy / RANDOM 0.740 <= 0.62: no" in paper_level_line(row, 4)  # the paper's ~0.59 for M = 4
