"""Fuzz the WAV reader (scipy.io.wavfile), with scale=1.0."""

import struct

from _harness import Harness, main


def seeds(folder):
    import numpy as np
    from scipy.io import wavfile

    x = np.sin(np.arange(24) / 3.0)
    wavfile.write(folder / "i16.wav", 1000, np.round(x * 20000).astype(np.int16))
    wavfile.write(folder / "stereo.wav", 8000, np.zeros((12, 2), dtype=np.int16))
    wavfile.write(folder / "u8.wav", 100, np.arange(0, 240, 10, dtype=np.uint8))
    wavfile.write(folder / "f32.wav", 48000, x.astype(np.float32))
    wavfile.write(folder / "i32_4ch.wav", 44100, np.zeros((6, 4), dtype=np.int32))
    # 24-bit PCM, written by hand (scipy.io.wavfile does not write it).
    frames = b"".join(int(v * 2**22).to_bytes(3, "little", signed=True) for v in x[:8])
    fmt = struct.pack("<HHIIHH", 1, 1, 1000, 3000, 3, 24)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", len(frames)) + frames
    (folder / "i24.wav").write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)


HARNESS = Harness(name="wav", suffix=".wav", seeds=seeds, instrument=("scipy.io._wavfile", "scipy.io.wavfile"),
                  read_kwargs={"scale": 1.0})

if __name__ == "__main__":
    main(HARNESS)
