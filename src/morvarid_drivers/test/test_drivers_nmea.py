"""SentenceDecoder (pynmea2 + checksum policy) and the None-safe field helpers."""

from __future__ import annotations

import datetime as dt

import pytest
from morvarid_drivers.framing import with_checksum
from morvarid_drivers.nmea import (
    Reject,
    Rejected,
    SentenceDecoder,
    latlon,
    nmea_date,
    opt_float,
    opt_int,
    signed,
    time_of_day,
)

BODY = "GGA,123519.00,4807.03800,N,01131.00000,E,1,08,0.9,545.4,M,46.9,M,,"
DEC = SentenceDecoder({"GGA", "HDT", "VNYMR", "PASHR"})


def reason(text, decoder=DEC):
    with pytest.raises(Rejected) as exc:
        decoder.decode(text)
    return exc.value.reason


@pytest.mark.parametrize(
    "talker", ["GP", "GN", "GL", "GA", "GB", "BD", "QZ", "IN", "II", "HE", "HC", "SD", "01", "9A"]
)
def test_any_talker(talker):
    s = DEC.decode(with_checksum(talker + BODY))
    assert s.kind == "GGA" and s.talker == talker
    assert s.get("lat") == "4807.03800" and s.get("gps_qual") == "1"


def test_p_digit_talker_is_not_taken_for_proprietary():
    # pynmea2 alone reads "$P1GGA" as proprietary manufacturer "1GG" (see nmea.py)
    s = DEC.decode(with_checksum("P1" + BODY))
    assert s.kind == "GGA" and s.talker == "P1"
    assert s.get("lon") == "01131.00000"


def test_lower_case_checksum_and_missing_checksum_policy():
    text = with_checksum("GP" + BODY)
    assert DEC.decode(text[:-2] + text[-2:].lower()).kind == "GGA"
    bare = "$GP" + BODY
    assert reason(bare) is Reject.NO_CHECKSUM
    lenient = SentenceDecoder({"GGA"}, accept_missing_checksum=True)
    s = lenient.decode(bare)
    assert s.kind == "GGA" and not s.checksum_ok


def test_rejection_reasons():
    good = with_checksum("GP" + BODY)
    assert reason(good[:-2] + ("00" if good[-2:] != "00" else "01")) is Reject.BAD_CHECKSUM
    assert reason(with_checksum("GPGSV,3,1,10")) is Reject.UNSUPPORTED
    assert reason(with_checksum("PGRME,15.0,M,45.0,M,25.0,M")) is Reject.UNSUPPORTED
    assert reason(with_checksum("G,1,2")) is Reject.UNPARSABLE
    assert reason(good + "x") is Reject.UNPARSABLE  # junk after the checksum
    assert reason(with_checksum("GP" + BODY.replace("4807", "48\x8107"))) is Reject.UNPARSABLE


def test_exclamation_sentence_reaches_the_same_path():
    assert DEC.decode(with_checksum("HCHDT,123.4,T", start="!")).kind == "HDT"


def test_hand_parsed_sentences_keep_their_fields():
    s = DEC.decode(with_checksum("VNYMR,+010.000,-001.500,+002.000"))
    assert s.kind == "VNYMR" and s.msg is None
    assert s.fields == ["+010.000", "-001.500", "+002.000"]
    assert s.at(1) == "-001.500" and s.at(7) is None


def test_empty_fields_are_none():
    s = DEC.decode(with_checksum("GPGGA,123519.00,,,,,0,00,,,M,,M,,"))
    assert s.get("lat") is None and s.get("horizontal_dil") is None
    assert s.get("ref_station_id") is None  # beyond the data: absent


def test_helpers_none_for_empty_value_error_for_garbage():
    assert opt_float(None) is None and opt_int(None) is None
    assert opt_float("-1.5") == -1.5 and opt_int("08") == 8
    for bad in ("abc", "nan", "inf", "1.2.3"):
        with pytest.raises(ValueError):
            opt_float(bad)
    assert latlon("4807.038", "N", True) == pytest.approx(48 + 7.038 / 60)
    assert latlon("01131.000", "W", False) == pytest.approx(-(11 + 31.0 / 60))
    assert latlon(None, "N", True) is None and latlon("4807.038", None, True) is None
    for dm, h, is_lat in (("4867.0", "N", True), ("48x7.0", "N", True), ("4807.0", "E", True)):
        with pytest.raises(ValueError):
            latlon(dm, h, is_lat)
    assert time_of_day("235959.80") == pytest.approx(86399.8)
    assert time_of_day("000000") == 0.0 and time_of_day(None) is None
    with pytest.raises(ValueError):
        time_of_day("246000")
    assert nmea_date("311223") == dt.date(2023, 12, 31)
    assert nmea_date("010199") == dt.date(1999, 1, 1)
    with pytest.raises(ValueError):
        nmea_date("320123")
    assert signed(1.2, "W", "E", "W") == -1.2 and signed(1.2, None, "E", "W") == 1.2
    assert signed(None, "E", "E", "W") is None
