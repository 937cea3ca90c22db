"""Fuzz the CSV/TSV/text table reader (read_csv via read_signal) and list_channels on tables."""

from _harness import Harness, check_channel, check_listing, main

SEEDS = {
    "time_accel_force.csv": "time,accel,force\n2.000000,0.909297427,4.000\n2.010000,0.904412189,4.020\n"
                            "2.020000,0.899312527,4.040\n2.030000,0.893996664,4.060\n",
    "semicolon_capital_time.csv": "Time;a\n0;1\n0.5;2\n1.0;3\n",
    "no_time.csv": "accel\n1\n2\n3\n",
    "decimal_comma_comments.csv": ("# DAQ export\n# channel: accel\nZeit;Beschleunigung\n"
                                   "0,000;1,5\n0,001;2,5\n0,002;3,5\n"),
    "tab.csv": "time\taccel\n0\t1\n0.5\t2\n1.0\t3\n",
    "whitespace_no_header.csv": "1.0 2.0\n3.0 4.0\n5.0 6.0\n",
    "bom_blank_lines.csv": "\ufefft,a\n\n0,1\n\n0.1,2e-3\n0.2,-3.5E+2\n",
    "two_time_columns.csv": "time,t,accel\n0,0,5\n0.1,0.1,6\n0.2,0.2,7\n",
    "rounded_times.csv": "t,a\n" + "\n".join(f"{round(i / 3000, 5)},{i}" for i in range(12)) + "\n",
    "bad_cell.csv": "t,a\n0,1\n0.1,oops\n0.2,3\n",
    "quoted_header.csv": '"time","acc el";x\n0,1;2\n0.1,"2";3\n0.2,3;4\n',
}


def seeds(folder):
    for name, text in SEEDS.items():
        (folder / name).write_text(text, encoding="utf-8")


def calls(path, options):
    from shaketable.io import list_channels, read_signal

    return [
        ("read_signal", lambda: check_channel(read_signal(path), path)),
        ("read_signal(fs=100)", lambda: check_channel(read_signal(path, fs=100.0), path)),
        ("read_signal(column=1, fs=1000)", lambda: check_channel(read_signal(path, column=1, fs=1000.0), path)),
        ("list_channels", lambda: check_listing(list_channels(path), path)),
    ]


HARNESS = Harness(name="csv", suffix=".csv", seeds=seeds, calls=calls)

if __name__ == "__main__":
    main(HARNESS)
