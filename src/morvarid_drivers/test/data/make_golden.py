"""Writes the golden serial captures in this directory (run once; the logs are shipped).

    python src/morvarid_drivers/test/data/make_golden.py

Each ``*.log`` is the byte stream of one device as a serial port would deliver it:
realistic sentence mixes and rates, with the framing faults of marine electronics
placed at known epochs (see FAULTS below and test_drivers_golden.py, which asserts on
them). Deterministic: no randomness, so the files never change unless this script does.
"""

from __future__ import annotations

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent


def cs(payload: str) -> str:
    c = 0
    for ch in payload.encode():
        c ^= ch
    return f"{c:02X}"


def s(payload: str, start: str = "$") -> str:
    return f"{start}{payload}*{cs(payload)}"


def lat_dm(lat: float) -> tuple[str, str]:
    m = abs(lat) * 60.0
    d = int(m // 60)
    return f"{d:02d}{m - 60 * d:08.5f}", "N" if lat >= 0 else "S"


def lon_dm(lon: float) -> tuple[str, str]:
    m = abs(lon) * 60.0
    d = int(m // 60)
    return f"{d:03d}{m - 60 * d:08.5f}", "E" if lon >= 0 else "W"


def hms(tod: float) -> str:
    tod %= 86400.0
    h = int(tod // 3600)
    m = int(tod % 3600 // 60)
    sec = tod - 3600 * h - 60 * m
    return f"{h:02d}{m:02d}{sec:05.2f}"


# --------------------------------------------------------------------------------------
# GNSS: a u-blox style multi-GNSS receiver at 5 Hz, sailing East at 1.0 m/s from the
# Caspian datum, across UTC midnight 31 Dec 2023 -> 1 Jan 2024.
LAT0, LON0 = 36.856451, 53.369
M_PER_DEG_LON = 111_320.0 * math.cos(math.radians(LAT0))
T0 = 86400.0 - 2.0  # 23:59:58.00
UBX_JUNK = bytes([0xB5, 0x62, 0x01, 0x07, 0x5C, 0x00]) + bytes(range(0x80, 0xA0))
UBX_JUNK_WITH_DOLLAR = bytes([0xB5, 0x62, 0x01, 0x24, 0x9A, 0x10, 0x7F])  # 0x24 = '$'


def gnss_epoch(k: int) -> dict[str, str]:
    tod = T0 + 0.2 * k
    lat = LAT0
    lon = LON0 + (1.0 * 0.2 * k) / M_PER_DEG_LON
    la, ns = lat_dm(lat)
    lo, ew = lon_dm(lon)
    t = hms(tod)
    date = "311223" if tod < 86400.0 else "010124"
    fix = k >= 2
    out = {}
    if fix:
        out["GGA"] = s(f"GNGGA,{t},{la},{ns},{lo},{ew},1,12,0.8,-27.40,M,-18.20,M,,")
        out["GSA"] = s("GNGSA,A,3,02,05,12,15,18,24,25,29,,,,,1.5,0.8,1.3,1")
        out["GST"] = s(f"GNGST,{t},9.8,0.80,0.60,90.0,0.62,0.78,1.50")
        out["RMC"] = s(f"GNRMC,{t},A,{la},{ns},{lo},{ew},1.944,90.0,{date},,,A,V")
        out["VTG"] = s("GNVTG,90.0,T,,M,1.944,N,3.600,K,A")
    else:
        out["GGA"] = s(f"GNGGA,{t},,,,,0,00,99.99,,,,,,")
        out["GSA"] = s("GNGSA,A,1,,,,,,,,,,,,,99.99,99.99,99.99,1")
        out["GST"] = s(f"GNGST,{t},,,,,,,")
        out["RMC"] = s(f"GNRMC,{t},V,,,,,,,{date},,,N,V")
        out["VTG"] = s("GNVTG,,T,,M,,N,,K,N")
    if abs(tod - round(tod)) < 1e-6:  # once a second
        d = (31, 12, 2023) if tod < 86400.0 else (1, 1, 2024)
        out["ZDA"] = s(f"GNZDA,{t},{d[0]:02d},{d[1]:02d},{d[2]},00,00")
        out["GSV"] = s("GPGSV,3,1,10,02,48,298,44,05,22,125,39,12,67,045,47,15,11,320,30,1")
    return out


ORDER = ("GGA", "GSA", "GSV", "GST", "RMC", "VTG", "ZDA")
GNSS_EPOCHS = 16


def gnss_log() -> bytes:
    out = bytearray()
    out += (s("GNTXT,01,01,02,u-blox AG - www.u-blox.com") + "\r\n").encode()
    out += (s("GNTXT,01,01,02,HW UBX-M8030 00080000") + "\r\n").encode()
    prev_gga = None
    for k in range(GNSS_EPOCHS):
        e = gnss_epoch(k)
        lines = [e[n] for n in ORDER if n in e]
        eol = "\r\n"
        if k == 2:  # '$$' in front of GGA
            lines[0] = "$" + lines[0]
        elif k == 3:  # GGA and GSA glued on one line
            lines[0:2] = [lines[0] + lines[1]]
        elif k == 4:  # NUL padding between the sentences
            lines = [ln + "\x00" * 6 for ln in lines]
        elif k == 5:  # lower-case checksum hex on GGA
            lines[0] = lines[0][:-2] + lines[0][-2:].lower()
        elif k == 6:  # VTG without checksum
            i = [n for n in ORDER if n in e].index("VTG")
            lines[i] = lines[i][: lines[i].rfind("*")]
        elif k == 7:  # GGA with one corrupted character: bad checksum
            ln = lines[0]
            lines[0] = ln.replace("1,12,0.8", "1,17,0.8")
        elif k == 8:  # an over-long GGA (valid checksum, 88 characters)
            t = hms(T0 + 0.2 * k)
            lines[0] = s(
                f"GNGGA,{t},3651.3870600000,N,05322.1400000000,E,1,12,0.8,-27.400,M,-18.200,M,,"
            )
        elif k == 9:
            eol = "\r"  # CR-only line ends
        elif k == 10:
            eol = "\n"  # LF-only line ends; this epoch is 00:00:00.00 (midnight)
        elif k == 12:  # binary (UBX) junk without a '$' right before GGA, same line
            out += UBX_JUNK
        elif k == 13:  # binary junk holding a 0x24 '$' byte, then GGA on the same line
            out += UBX_JUNK_WITH_DOLLAR
        elif k == 14:  # the receiver re-sends the previous GGA: stale
            lines.insert(1, prev_gga)
        prev_gga = e["GGA"]
        for ln in lines:
            out += (ln + eol).encode("latin-1")
    # a run of binary without any line end, longer than any sentence, then a last fix
    out += bytes(range(0x80, 0x100)) * 2
    out += b"\r\n"
    out += (gnss_epoch(GNSS_EPOCHS)["GGA"] + "\r\n").encode()
    # an unterminated partial sentence at the end of the capture (port closed mid-line)
    out += gnss_epoch(GNSS_EPOCHS + 1)["GGA"][:30].encode()
    return bytes(out)


# --------------------------------------------------------------------------------------
# Compass: a fluxgate (HDG, HDT) at 10 Hz and a rate gyro's ROT, turning to starboard at
# 3 deg/s from 350 deg through North; variation 5.3 E, deviation 1.2 W.
COMPASS_N = 20


def compass_heading(k: int) -> float:
    return (350.0 + 0.3 * k) % 360.0  # true heading, deg


def compass_log() -> bytes:
    out = bytearray()
    for k in range(COMPASS_N):
        true = compass_heading(k)
        sensor = (true - 5.3 + 1.2) % 360.0  # true = sensor + dev(-1.2) + var(+5.3)
        lines = [
            s(f"HCHDT,{true:.1f},T"),
            s(f"HCHDG,{sensor:.1f},1.2,W,5.3,E"),
            s("TIROT,180.0,A"),
        ]
        if k == 3:
            lines[0] = lines[0][:-2] + lines[0][-2:].lower()
        elif k == 5:
            lines[1] = "\x00\x00" + lines[1]  # NUL padding in front
        elif k == 7:
            lines[0:2] = [lines[0] + lines[1]]  # glued
        elif k == 9:
            lines[0] = lines[0].replace(",T*", ",T,*")  # extra field: bad checksum
        elif k == 11:
            lines[1] = s("HCHDG,,,,,")  # no heading
        elif k == 13:
            lines[0] = lines[0][: lines[0].rfind("*")]  # missing checksum
        eol = "\r" if k == 15 else "\r\n"
        for ln in lines:
            out += (ln + eol).encode("latin-1")
    out += (s("HCHDM,001.5,M") + "\r\n").encode()
    out += (s("HEHDT,001.5,T") + "\r\n").encode()  # a gyro compass talker
    return bytes(out)


# --------------------------------------------------------------------------------------
# IMU: VectorNav VN-100 $VNYMR at 50 Hz, boat level-ish, yaw 10 deg true, rolling.
IMU_N = 25


def vnymr(k: int) -> str:
    yaw = 10.0 + 0.02 * k
    pitch = -1.5
    roll = 2.0 * math.sin(0.1 * k)
    vals = [f"{yaw:+08.3f}", f"{pitch:+08.3f}", f"{roll:+08.3f}"]
    vals += [f"{m:+07.4f}" for m in (0.2659, -0.0469, 0.3850)]
    vals += [f"{a:+07.3f}" for a in (0.257, -0.342, -9.797)]
    vals += [f"{g:+08.5f}" for g in (0.00349, -0.00012, 0.00698)]
    return s("VNYMR," + ",".join(vals))


def imu_log() -> bytes:
    out = bytearray()
    for k in range(IMU_N):
        ln = vnymr(k)
        if k == 4:
            out += (ln[:57] + "\r\n").encode()  # cut mid-line (power glitch)
            continue
        if k == 8:
            ln = ln + vnymr(100)  # glued to a second one
        if k == 12:
            ln = ln.replace("+010.240", "+010.24O")  # letter O for 0: bad checksum
        if k == 16:
            ln = ln[:-2] + ln[-2:].lower()
        if k == 20:
            ln = ln[: ln.rfind("*")] + "*XX"  # checksum output disabled
        out += (ln + "\r\n").encode()
    return bytes(out)


def pashr_log() -> bytes:
    out = bytearray()
    for k in range(5):
        t = hms(43200.0 + 0.1 * k)
        out += (
            s(f"PASHR,{t},90.{k:02d},T,-1.50,+2.00,0.05,0.030,0.030,0.100,1,1") + "\r\n"
        ).encode()
    out += (s("PASHR,120000.50,,T,,,,,,,0,0") + "\r\n").encode()  # no attitude
    out += (s("PASHR,1200") + "\r\n").encode()  # short: unparsable
    return bytes(out)


# --------------------------------------------------------------------------------------
# Echo sounder (centre): DBT + DPT at 5 Hz, MTW at 1 Hz, bottom lost for two pings.
SONAR_N = 15


def sonar_depth(k: int) -> float:
    return 6.20 + 0.05 * k  # below transducer, m


def sonar_log() -> bytes:
    out = bytearray()
    for k in range(SONAR_N):
        d = sonar_depth(k)
        if k in (6, 7):
            lines = [s("SDDBT,,f,,M,,F"), s("SDDPT,,0.30,100.0")]
        else:
            lines = [
                s(f"SDDBT,{d / 0.3048:.1f},f,{d:.2f},M,{d / 1.8288:.1f},F"),
                s(f"SDDPT,{d:.2f},0.30,100.0"),
            ]
        if k % 5 == 0:
            lines.append(s("SDMTW,19.8,C"))
        if k == 3:
            lines[1] = "$$" + lines[1][1:]
        elif k == 9:
            lines[0] = lines[0][: lines[0].rfind("*")]  # missing checksum
        elif k == 11:
            lines[1] = lines[1].replace("100.0", "10O.0")  # bad checksum
        for ln in lines:
            out += (ln + "\r\n").encode()
    out += (s("SDDBT,24.6,f,,M,,F") + "\r\n").encode()  # old sounder: feet only
    return bytes(out)


def main() -> None:
    for name, data in (
        ("gnss_receiver.log", gnss_log()),
        ("compass_fluxgate.log", compass_log()),
        ("imu_vn100.log", imu_log()),
        ("imu_pashr.log", pashr_log()),
        ("sonar_center.log", sonar_log()),
    ):
        (HERE / name).write_bytes(data)
        print(f"{name}: {len(data)} bytes")


if __name__ == "__main__":
    main()
