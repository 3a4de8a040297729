import math

from morvarid_campaign.tasks import _line_metrics


def test_line_metrics_leave_out_lines_with_no_number_in_any_order():
    a = _line_metrics([0.2, None, 0.4], [float("nan"), 0.1, 0.3])
    b = _line_metrics([0.2, None, 0.4], [0.1, 0.3, float("nan")])
    assert a["rmse_line0"] == 0.2 and math.isnan(a["rmse_line1"])
    assert a["rmse_max"] == 0.4 and abs(a["rmse_mean"] - 0.3) < 1e-12
    assert a["est_rmse_max"] == b["est_rmse_max"] == 0.3
    empty = _line_metrics([None], [None])
    assert math.isnan(empty["rmse_max"]) and math.isnan(empty["est_rmse_max"])
