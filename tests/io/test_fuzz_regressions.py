"""Inputs the atheris fuzzers (``fuzz/run.py``) found that broke a reader's contract, minimised.

The contract: for any file content ``read_signal`` and ``list_channels`` give a Channel (or a
channel list) or raise InputFileError with a one-line message naming the file. Each case below
failed before the fix (the "was:" comment says how); the bytes are the fuzzer's input after
minimisation (deleting bytes, or reverting bytes to the seed file they were mutated from, while
the old code still failed the same way), except where the comment says the input was rebuilt by
hand or the bug found otherwise. Larger inputs are stored zlib-compressed.
"""

import base64
import os
import subprocess
import sys
import textwrap
import threading
import zlib

import pytest

from shaketable.errors import InputFileError
from shaketable.io import list_channels, read_signal

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # the libraries warn about the corrupt inputs


def _z(*parts: str) -> bytes:
    return zlib.decompress(base64.b64decode("".join(parts)))


def _calls(path):
    """The reads each fuzz harness makes."""
    kw = {"scale": 1.0} if path.suffix == ".wav" else {}
    return [lambda: read_signal(path, **kw), lambda: read_signal(path, column=1, fs=1000.0, **kw),
            lambda: list_channels(path)]


CRASHES = [
    # was: struct.error in wavfile._read_riff_chunk: the file ends after 'RIFF' (4 bytes)
    pytest.param('.wav', b'RIFF',
                 'not a readable WAV file (it ends inside a chunk header)', id='wav_riff_tag_only'),
    # was: struct.error in wavfile._read_fmt_chunk: the file ends inside the fmt chunk (16 bytes)
    pytest.param('.wav', b'RIFFT\x00\x00\x00WAVEfmt ',
                 'not a readable WAV file (it ends inside a chunk header)', id='wav_fmt_chunk_cut'),
    # was: struct.error in wavfile._skip_unknown_chunk: a chunk size field cut short (43 bytes)
    pytest.param('.wav', b'RIFF\x92\x00\x00\x00WAVEfmt \x12\x00\x00\x00\x03\x00\x01\x00\x80\xbb\x00\x00\x00\xee\x02RIFF\x00\x04\x00 \x00\x00\x00f',
                 'not a readable WAV file (it ends inside a chunk header)', id='wav_chunk_header_cut'),
    # was: UnboundLocalError in wavfile.read: a RIFF/WAVE file with neither fmt nor data chunk (20 bytes)
    pytest.param('.wav', b'RIFF<\x00\x00\x00WAVEx\x82\x8c\x96\xa0\xaa\xb4\xbe',
                 'not a readable WAV file (it ends before a fmt and a data chunk)', id='wav_no_fmt_or_data_chunk'),
    # was: ZeroDivisionError in wavfile._read_data_chunk: 48641 channels, block align 2 (44 bytes)
    pytest.param('.wav', b'RIFFT\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00\x01\xbe\xe8\x03\x00\x00\xd0\x07\x00\x00\x02\x00\x10\x00data\xc4l\xb7\xf5',
                 'not a readable WAV file (its fmt chunk gives 0 channels, or fewer bytes', id='wav_block_align_below_channels'),
    # was: ZeroDivisionError in wavfile._read_data_chunk: a second fmt chunk with 0 channels (68 bytes)
    pytest.param('.wav', b'RIFF<\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00\x01\x00d\x00\x00\x00d\x00\x00\x00\x01\x00\x08Efmt \x10\x00\x00\x00\x01\x00\x00\x00d\x00\x00\x00d\x00\x00\x00\x01\x00\x08\x00data\x00\xf9\x14\x1e',
                 'not a readable WAV file (its fmt chunk gives 0 channels, or fewer bytes', id='wav_zero_channels'),
    # was: TypeError in wavfile._read_data_chunk: IEEE-float samples of 24932 bytes (58 bytes)
    pytest.param('.wav', b'RIFF\x92\x00\x00\x00WAVEfmt \x12\x00\x00\x00\x03\x00\x01\x00\x80\xbb\x00\x00\x00\xee\x08\x00da \x00\x00\x00fact\x04\x00\x00\x00\x18\x00\x00\x00data\xa7>|M',
                 "not a readable WAV file (data type '<f24932' not understood)", id='wav_float_container_of_odd_size'),
    # was: read_signal returned a Channel of 0 samples (a float WAV whose data chunk is empty) (58 bytes)
    pytest.param('.wav', b'RIFF\x92\x00\x00\x00WAVEfmt \x12\x00\x00\x00\x03\x00\x01\x00\x80\xbb\x00\x00\x00\xee\x02\x00\x04\x00 \x00\x00\x00fact\x04\x00\x00\x00\x18\x00\x00\x00data\x00\x00\x00\x00',
                 'the WAV file holds no samples', id='wav_empty_data_chunk'),
    # was: a Channel with fs=0.0 (a fmt chunk with sample rate 0); found by the first fuzzing run, whose
    # input was not kept: rebuilt by hand
    pytest.param('.wav', b'RIFF,\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00'
                 b'\x02\x00\x10\x00data\x08\x00\x00\x00\x01\x00\x02\x00\x03\x00\x04\x00',
                 'not a readable WAV file (sample rate 0 Hz)', id='wav_sample_rate_0'),
    # was: tokenize.TokenError from numpy's header parser: an unterminated bracket (128 bytes)
    pytest.param('.npy', _z('eNoBgAB//5NOVU1QWQEAdgB7J2Rlc2NUcnVlLCAnc2hhcGUnICAgCgAAAAAQhqc+fE0eP6RqVz/s0Hg/DtN+P7fHaD8oHDk/ox/q'
       'PsOBED5AJEO+sVMAv8+9Qb/l022/grt/vxB8db9bNlC/zQQUv4wPj777UU09wJC/PkYwKD9GFF4/oYV7b+Ix5A=='),
                 'not a readable .npy array (its header does not parse: EOF in multi-line statement', id='npy_header_unterminated_statement'),
    # was: tokenize.TokenError from numpy's header parser: an unterminated triple-quoted string (128 bytes)
    pytest.param('.npy', _z('eNqb7BfqGxDJyFDGUK2eklqcXKRulZIKJBTcEnOKU3UU1AkCHYVaBVzgPxRAeVDRohIVuAoA1/8fgw=='),
                 'not a readable .npy array (its header does not parse: EOF in multi-line string', id='npy_header_unterminated_string'),
    # was: SyntaxError from numpy.dtype(',i2') (ast.literal_eval of the repeat count) (128 bytes)
    pytest.param('.npy', b"\x93NUMPY\x01\x00v\x00{'descr': ',i2', 'fortran_order': False, 'shape': (24, 3), }"
                 + b" " * 57 + b"\n",
                 'not a readable .npy array (its header does not parse: invalid syntax', id='npy_descr_string_numpy_cannot_parse'),
    # was: TypeError from numpy's header check, sorting the keys b'shape' and 'descr' (128 bytes)
    pytest.param('.npy', b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False,B'shape': (3, 2, 2), }"
                 + b" " * 53 + b"\n  ",
                 "not a readable .npy array (its header does not parse: '<' not supported", id='npy_header_keys_of_bytes_and_str'),
    # was: NotImplementedError in zipfile: compression method 65535 (648 bytes)
    pytest.param('.npz', _z('eNoL8GZm0WVg+PEfCBQYLng+y/gPBZwMIgxJOfnJ2Xp5BZWMDAIMDEwMEAClJ/uF+gZEMjKUMVSrp6QWJxepWymo26RZqOsoqKfl'
       'F5UUJebF5xelpILE3RJzilOB4sUZiQWpQL6GkYmOgpGmjkKtArmAiwEVNBxr6GI79OGKPZTenzpdoWL9ycf2UHr/Ox7O/pC3r+yh'
       '9H4v1eZmWan39lB6f5mU+KnEW+/tofR+ty0XX32TeGsPpfcn1Z1gaFV+bg+l97/ON8j44nzXHkrvj766LddC4JA9lN5vMl36Q3vK'
       'CRhtf73ZVquM68F+KG2/Tu7O3Z3mL/ZDaXvd733zana93Q+l7a8uTfYt+P5+P5S2N5754Gvj+nf7obS9sKBpzGm2V/uhtL3xhpiZ'
       'Mxse7YfS9gcWbej6+PDifihtf0JPL8J+1UoYvT/6w2EGiU/X7aH0fg6u3EMcbE/tofR+nqU9pzsOvbaH0vuL6pdqbyl4bw+l9wd4'
       'MzLpMuuCwl6fgUERnHjAaQOIOZEjhhFEwpNSgDcrG0iAEQjNgbQ1ODkBAJfc/c8='),
                 'not a readable .npz archive (That compression method is not supported)', id='npz_unsupported_compression'),
    # was: NotImplementedError in zipfile: zip file version 21.0 in the central directory (133 bytes)
    pytest.param('.npz', _z('eNoL8GZmCfBmZNJl1mVgYOAAYkUGvvOJ4SuArAdAzMmAAA2MQIIlMTk5NUcvr6ASrO3bJbg2q6d3F7oBWR1AzIai7TGQTCuG6GFl'
       'YwXymIAwG0gngoxkAAB1YBRa'),
                 'not a readable .npz archive (zip file version 21.0)', id='npz_unsupported_zip_version'),
    # was: NotImplementedError in zipfile: 'compressed patched data (flag bit 5)' (255 bytes)
    pytest.param('.npz', _z('eNoL8GZm0WVgYOAAYkUGq6d3F/6HAjYGEYa0Yr28gkpGBgGGDgYIcIPSs9+Iv5IWOHki4FjA2nmToubELMlbuiBvcubCdYsXzJsW'
       'HxI0ZYb4/Pgpk7iEyr3PaPqxdomnq4gtYfopNcuKayuXCKOeMhvQygBvRiZdZoT9fOcTw1cAWQ+AmJMBARoYQWRicnJqDshBMG3K'
       'SM4GOQzkSDYUbY+BJMQTAd6sYCkmIMwGGQY2EgAGXz0c'),
                 "not a readable .npz archive (entry 'accel' is at an invalid offset)", id='npz_patched_data_flag'),
    # was: NotImplementedError in zipfile: 'strong encryption (flag bit 6)' (255 bytes)
    pytest.param('.npz', _z('eNoL8GZm0WVkYKiyLK+//O7XXybT/1DAxiDCkFasl1dQycggwNDBAAFuUHr2G/FX0gInTwQcC1g7b1LUnJgleUsX5E3OXLhu8YJ5'
       '0+JDgqawQlWWe5/R9GftEk9XEVvC9FNqlhXXVi4RRj1lNg4GhgBvRiZdZlugKiCHQZGB73xi+Aog6wEQczIgQAMjiExMTk7NATkI'
       'ok0XKMQF1mb19O5CkMNAjmRD0fYYSEI8EeDNygZyEhMQZoMMAxsJAOMCPPo='),
                 "not a readable .npz archive (entry 'accel' is at an invalid offset)", id='npz_strong_encryption_flag'),
    # was: RuntimeError in zipfile: an encrypted member, password required (482 bytes)
    pytest.param('.npz', _z('eNoL8GZm0WVgYOAAYkUGvvOJ4f+hgJNBhCExOTk1Ry+voJKRQYDhASMDGKyAUAyz34i/khY4eSLgWMDaeZOi5sQsyVu6IG9y2qJ1'
       'ixfMmxYfEjRlhvj8+CmTuITKvc9o+rF2iaeriC1h+inlpmY1y4prK9cTZj02BYGM6Lzwx9rp+1W07/w728pVve906bfb/ek3sk9E'
       '3NKfVp9aviPwwDnHo5X3jyW0/X3+3epdfZVlef3ld7/+Mpku/b34LNO3+amCN+8fvr//ffmC9W8bOX+/vcNj8uauy6M34tvCbjMz'
       'BKB40erp3YUwL7IBvZhWDPNfB9Rfbvj9l7mQkP/AnhNh1FNmA1oZ4M3IpMusywANvKegIAaF4AMg5mRAgAawAniAw7QhOxvkMJAj'
       '2VC0PQaSEE8EeLOCpZiAMBtkGNhIABZFo8M='),
                 "not a readable .npz archive (File <ZipInfo filename='accel.npy'", id='npz_encrypted_member'),
    # was: zlib.error in zipfile: invalid distance code (482 bytes)
    pytest.param('.npz', _z('eNoL8GZm0WVgYOAAYkUGvvOJ4f+hgJNBhCExOTk1Ry+voJKRQYDhAQMErIDSs9+Iv5IWOHki4FjA2nmToubELMlbuiBvctqidYsX'
       'zJsWHxI0ZYb4/Pgpk7iEyr3PaPqxdomnq4gtYfop5aZmNcuKayvXE2Y9NgWBjOi88Mfa6ftVtO/8O9vKVb3vdOm32/3pN7JPRNzS'
       'n1afWr4j8MA5x6OV948ltP19/t3qXX2VZXn95Xe//jKZLv29+CzTt/mpgsvvH76//335gvVvGzl/v73DY/LmrsujN+Lb1t5mZghA'
       '8aLV07sLYV5kA3oxrRjmvw6ov9zw+y9zISH/gT0nwqinzAa0MsCbkUmXGTWIQSEICk1OBgRoYASR8ABH1wZyNshhIEeyoWh7DCQh'
       'ngjwZgVLMQFhNsgwsJEA4VejKg=='),
                 'not a readable .npz archive (Error -3 while decompressing data: invalid', id='npz_corrupt_deflate_stream'),
    # was: zlib.error in zipfile: invalid distance too far back (259 bytes)
    pytest.param('.npz', _z('eNoL8GZmCQBiXQYGBg4gVmSwenp34X8oYGMQYUgr1ssrqGRkEGDoYIAANyg9+434K2mBkycCjgWsnTcpak7MkrylC/ImZy5ct3jB'
       'vGnxIUFT+sXnx0+ZxCVU7n1G04+1Szz9r9gSpp9Ss6y4tnKJMOopswGtDPBmZNJlRtjPdz4xfAWQ9QCIORkQoIERRCYm56TmgByE'
       'rg3kbJDDgI5UYEPR9hhIQjwR4M0KlmICwmyQYWAjASFVPpQ='),
                 "not a readable .npz archive (entry 'aclel' is at an invalid offset)", id='npz_corrupt_deflate_stream_2'),
    # was: InputFileError of several lines: npTDMS's message quotes an object path holding newlines (324 bytes)
    pytest.param('.tdms', _z('eNoLcQnO5WNg+JEhxMDwlAECljJCaBYglgGx9f8TBcAa8hJzUxWANDMQF5XmgYT01dPVQfIgo0A4mxnK4IBKQil99SR1ESCbk4EB'
       'RjOoQJWRAgTaltvV+MrZL8kKt39zocKe73Kd/fbjGfYaMpb2IRD/MoD86wFVrwGlGbmg7pKAOJ+RSLsBKTdD8w=='),
                 'not a readable TDMS file (ValueError: Raw data index for', id='tdms_error_message_quotes_raw_bytes'),
    # was: InvalidParameterError not naming the file (fs=-2.9e+253 Hz), and list_channels gave that fs (181 bytes)
    pytest.param('.tdms', _z('eNoLcQnO5WNgYMgQcmDwZGQAg04IxcAMxCAh/f9AABLgAHHUjVHEBMBiJYlJOanq+uqJycmpOeoiQDEuqGYJqGFMQMwDxOVp8Zl5'
       'yUWpual5JSA1f1Z+vOSbFNDNDWSX5mWWxBeXFGXmpSsAuQ1dbIc+XJF6b18mJX4q8RbQQpCBLAwMAECHKpk='),
                 "channel 'table/accel' wf_increment -3.491753744649773e-254 is not a", id='tdms_negative_wf_increment'),
    # was: ValueError from float(): a wf_increment string that is no number (211 bytes)
    pytest.param('.tdms', _z('eNoLcQnO5WNgYMgQYmDYzgABPVCaBYgZgVj/PxDABPTV09VhfA4oX1+9WF0GyFaAamCCGsDNgAAItSXqIkA2F1QtC1QexOYB4vK0'
       '+My85KLU3NS8EgWIFLOBnilImhmIE5OSYSYea+hiO/Thin3qdIWK9Scf27/j4ewPefvKHgBiHSQR'),
                 "channel 'g/t' wf_increment", id='tdms_wf_increment_not_a_number'),
    # was: IndexError in labfiles._parse_lvm: a Decimal_Separator line without a tab (37 bytes)
    pytest.param('.lvm', b'LabVIEW Measurement\nDecimal_Separator',
                 'truncated LVM file (no channel header)', id='lvm_decimal_separator_without_value'),
    # was: scipy MatReadError (not a ValueError): an empty file (0 bytes)
    pytest.param('.mat', b'',
                 'file is empty', id='mat_empty_file'),
    # was: scipy MatReadError: 'Mat file appears to be truncated' (1 bytes)
    pytest.param('.mat', b'\xf6',
                 'not a readable MATLAB file (truncated: 1 bytes)', id='mat_one_byte'),
    # was: scipy MatReadError 'first 20 bytes == 0'; found by the first fuzzing run, input rebuilt by hand
    pytest.param('.mat', bytes(20), 'Mat file appears to be corrupt (first 20 bytes == 0)', id='mat_20_zero_bytes'),
    # was: IndexError in scipy _get_matfile_version: 20 bytes without a v4 type code (20 bytes)
    pytest.param('.mat', b'atform: posix\x00\x00\x00\x00\x01\x00\x00',
                 'not a readable MATLAB file (no v4, v5-v7 or v7.3 header)', id='mat_v5_header_cut'),
    # was: KeyError in scipy VarReader4.read_header: data type digit 7 (20 bytes)
    pytest.param('.mat', b'M\x00\x00\x00\x00\x01accel\x00\x00\x00\x00\x00\x00\x00\x00\x00',
                 'not a readable MATLAB v4 file (unknown type code 7)', id='mat_v4_unknown_type_code'),
    # was: MemoryError in scipy VarReader4.read_sub_array: a 2**33-element matrix in 20 bytes (20 bytes)
    pytest.param('.mat', b'\x01\x00\x00\x00\x00\x00\x00\x06\x00\x00\x00accel\x00\x00\x00\x00',
                 "not a readable MATLAB v4 file (Not enough bytes to read matrix ''; is", id='mat_v4_huge_dimensions'),
    # was: InputFileError of two lines: scipy's message quotes a name ending in a newline (21 bytes)
    pytest.param('.mat', b'\x00\x00\x00\x00\x01\x00\x00\xff\xff\xff\xff\xff\xff\xc3\x00\x18\xf2\xd7?\x08\n',
                 "not a readable MATLAB v4 file (Not enough bytes to read matrix ' '; is", id='mat_v4_name_with_newline'),
    # was: IndexError in scipy VarReader4.read_sparse_array: a sparse matrix with no entries (60 bytes)
    pytest.param('.mat', b'\x01\x00\x00\x00\x00((\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x00\x00\x00\x02\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00',
                 'not a readable MATLAB v4 file (index -1 is out of bounds for axis 0', id='mat_v4_empty_sparse_matrix'),
    # was: zlib.error in scipy ZlibInputStream: an miCOMPRESSED element with a bad zlib header (138 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwsLAyNLUyMFAwMjAy'
       'YyADMHr68gMpiDkAkyUW7A=='),
                 'not a readable MATLAB v5 file (Error -3 while decompressing data:', id='mat_v5_corrupt_zlib_header'),
    # was: zlib.error in scipy ZlibInputStream: unknown compression method (138 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwsLAyNLUyMFYwMjAy'
       'YyADMHr68gOpd2AOAJU3Fps='),
                 'not a readable MATLAB v5 file (Error -3 while decompressing data:', id='mat_v5_unknown_compression_method'),
    # was: UnboundLocalError in scipy VarReader5.array_from_header: array class 0 (176 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwsLAyNLUyMFAwMjAy'
       'Y8AGDBnwAkZPXz4g9QGI2YCYA4i//AcDBlYonwmIJUBKGZgZEpOTGQDP0h8Y'),
                 'no numeric channel in the file', id='mat_v5_unknown_array_class'),
    # was: KeyError from h5py (h5o.open): one byte of the 'fs' dataset's type changed (2760 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNczVvB1DNFNy8xJ1VEIyEksScsvyrVScPfxi3A0M9FRcC5KTSxJTVHIz7NSCMkoVfBKzFNQMFQwMLACIwUjAyMz'
       'BQ8XN1OF4uSM1NxEBUM9oKieAjbAAANMnr4Mo2BAQScwzni5pLjAHA4OBhYGAWjcQKj/UHCCC5UP058ApRmhdAeUXsEEE2cEy0lA'
       'xQWh5qOrCwlydQWp/o8GYPYYsEBojtEoG5HAw9UxAERHQPmw9HSCCVVdWjGETkxORkmXDmTay8jACjGDEcbXgNBMjCjm46KZgS4F'
       'sQUV7KFp14HBgpvB5D8zRJ4VKAqSZ2KCGMgB9RkzIyypo6f4igGNh2A/fxdGYOEgAHMNK371MNcrMI+mYXLSlQRaepLAk65MiEpX'
       'HNAoOTCo0tUoGEDg0A8vHo81dLEd+nDFPnW6QsX6k4/t3/Fw9oe8fWXvpdrcLCv13r5MSvxU4q339m5bLr76JvHWPqnuBEOr8nP7'
       '1/kGGV+c79pHX92WayFwyN5kuvSH9pQT+68322qVcT3Yv07uzt2d5i/2637vm1ez6+3+q0uTfQu+v99vPPPB18b17/YLC5rGnGZ7'
       'td94Q8zMmQ2P9h9YtKHr48OL+0/o6UXYr1ppH/3hMIPEp+v2HFy5hzjYntrzLO053XHotX1R/VLtLQXv7QFk07QS'),
                 "not a readable HDF5 file (object 'fs': 'Unable to synchronously open", id='mat73_unopenable_object'),
    # was: RuntimeError from h5py (visititems): bad object header message count (2760 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNczVvB1DNFNy8xJ1VEIyEksScsvyrVScPfxi3A0M9FRcC5KTSxJTVHIz7NSCMkoVfBKzFNQMFQwMLACIwUjAyMz'
       'BQ8XN1OF4uSM1NxEBUM9oKieAjbAAANMnr4Mo2BAQScwzni5pLjAHA4OBhYGAWjcQKj/UHCCC5UP058ApRmhdAeUXsEEE2cEy0lA'
       'xQWh5qOrCwlydQWp/o8GYPYYsEBojtEoG5HAw9UxAERHQPmw9HSCCVVdWjGETkxORkmXDmTay8jACjGDEcbXgNBMjCjm46KZgS4F'
       'sQUV7KFp14HBhJvB5D8zRJ4VKAqSZ2KCGMgB9RkzIyypo6f4igGNh2A/fxdGYOEgAHMNK371MNcrMI+mYXLSlQRaepKgOF1xQKPk'
       'wGgkjAJo4dgPLx6PNXSxHfpwxT51ukLF+pOP7d/xcPaHvH1l76Xa3Cwr9d6+TEr8VOKt9/ZuWy6++ibx1j6p7gRDq/Jz+9f5Bhlf'
       'nO/aR1/dlmshcMjeZLr0h/aUE/uvN9tqlXE92L9O7s7dneYv9ut+75tXs+vt/qtLk30Lvr/fbzzzwdfG9e/2Cwuaxpxme7XfeEPM'
       'zJkNj/YfWLSh6+PDi/tP6OlF2K9aaR/94TCDxKfr9hxcuYc42J7a8yztOd1x6LV9Uf1S7S0F7+0BBmSzlg=='),
                 'not a readable HDF5 file (walking its groups: Object visitation failed', id='mat73_bad_object_header'),
    # was: UnicodeDecodeError from h5py (visititems): a link name that is no UTF-8 (2760 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNczVvB1DNFNy8xJ1VEIyEksScsvyrVScPfxi3A0M9FRcC5KTSxJTVHIz7NSCMkoVfBKzFNQMFQwMLACIwUjAyMz'
       'BQ8XN1OF4uSM1NxEBUM9oKieAjbAAANMnr4Mo2BAQScwzni5pLjAHA4OBhYGAWjcQKj/UHCCC5UP058ApRmhdAeUXsEEE2cEy0lA'
       'xQWh5qOrCwlydQWp/o8GYPYYsIzG1UgGHq6OASA6AsqHpacTTKjq0oohdGJy8n/kdOlApr2MDKwQMxhhfA0IzcSIku5x0cxAl4LY'
       'ggr2DBxQl5hwM5j8Z4bIswJFQfJMTBADOaA+Y2aEKodRcFAxoPEQ7OfvwggsHARgrmHFrx7megXm0TRMTrqSQEtPEhSnKw5olBwY'
       'VOlqFAwgcOiHF4/HGrrYDn24Yp86XaFi/cnH9u94OPtD3r6y91JtbpaVem9fJiV+KvHWe3u3LRdffZN4a59Ud4KhVfm5/et8g4wv'
       'znfto69uy7UQOGRvMl36Q3vKif3Xm221yrge7F8nd+fuTvMX+3W/982r2fV2/9Wlyb4F39/vN5754Gvj+nf7hQVNY06zvdpvvCFm'
       '5syGR/sPLNrQ9fHhxf0n9PQi7FettI/+cJhB4tN1ew6u3EMcbE/teZb2nO449Nq+qH6p9paC9/YA9iG1BQ=='),
                 "not a readable HDF5 file (walking its groups: 'utf-8' codec can't", id='mat73_undecodable_link_name'),
    # was: ValueError from h5py (Dataset.dtype): a float type with no numpy equivalent (2240 bytes)
    pytest.param('.mat', _z('eNrr9HBx4+WS4mIAAQ4OBhYGAQZk8B8KDnCg8mHyCVCaEUp3QOkVTDBxZrCcBFRcAGq+AjOEHwEVDwlydQWp/o8GYPZ0sEBoDoZR'
       'MBKBh6tjAHJ6gaXSE0yo6hKTk1NzkNKjB4X2CkJtQk/XPAwW8PQtAkyVacVQ9Qr20DTqwGDCzWDynxk1f0Ck+h0YGVghYowweUgO'
       'YWSECMDyC4xmBrIYsZoPsYAVKAqSZ2JiYoTkE4hOZkZYljmA5rOOQRW/wX7+LowMcMcyVDCPpvlRMAroBY41dLEd+nDFPnW6QsX6'
       'k4/t3/Fw9oe8fWXvpdrcLCv13r5MSvxU4q339m5bLr76JvHWPqnuBEOr8nP71/kGGV+c79pHX92WayFwyN5kuvSH9pQT+68322qV'
       'cT3Yv07uzt2d5i/2637vm1ez6+3+q0uTfQu+v99vPPPB18b17/YLC5rGnGZ7td94Q8zMmQ2P9h9YtKHr48OL+0/o6UXYr1ppH/3h'
       'MIPEp+v2HFy5hzjYntrzLO053XHotX1R/VLtLQXv7QH1/Jfh'),
                 "not a readable HDF5 file (dataset 'accel': Insufficient precision in", id='mat73_float_type_beyond_numpy'),
    # was: ValueError from h5py (attrs.get): the file's fs attribute of such a type (2240 bytes)
    pytest.param('.mat', _z('eNrr9HBx4+WS4mIAAQ4OBhYGAQZk8B8KDnCg8mHyCVCaEUp3QOkVTDBxZrCcBFRcAGq+AjOEHwEVDwlydQWp/o8GYPZ0sEBoDoZR'
       'MBKBh6tjAHJ6gaXSE0yo6hKTk1NzkNKjB4X2CkJtQk/XPAwW8PQtAkyVacVQ9Qr20DTqwGDCzWDyn5kZJX9ApPodGBlYIWKMsHwC'
       'ySGMjBABWH6B0cxAFiNW8yHyrEBRkDwTExMjJJ9AdDIzwrLMATSfdQyq+A3283dhZIA7lqGCeTTNj4JRQC9wrKGL7dCHK/ap0xUq'
       '1p98bP+Oh7M/5O0rey/V5mZZqff2ZVLipxJvvbd323Lx1TeJt/ZJdScYWpWf27/ON8j44nzXPvrqtlwLgUP2JtOlP7SnnNh/vdlW'
       'q4zrwf51cnfu7jR/sV/3e9+8ml1v919dmuxb8P39fuOZD742rn+3X1jQNOY026v9xhtiZs5seLT/wKINXR8fXtx/Qk8vwn7VSvvo'
       'D4cZJD5dt+fgyj3EwfbUnmdpz+mOQ6/ti+qXam8peG8PAPccl+E='),
                 "not a readable HDF5 file (the file attribute 'fs': Insufficient", id='mat73_attribute_float_type_beyond_numpy'),
    # was: RuntimeError from h5py (visititems): incorrect metadata checksum (6336 bytes)
    pytest.param('.h5', _z('eNrr9HBx4+WS4mLm4GCAgf9QcEACwjeAik9xDLno7+ESxMRQwSSErBAGuJgYGBkY2AQYgBRrSWJSTupmmJkuDFQBhQ9mkOCExOTk'
       '1BwzRuo6Qevjns1gJzAyMDKKMDAwMTIyQgOKAUYzizAwCirYM0DC1IHBhJvB5D8zAwMr0HXMXBxAlzMzMnCgmisqxMCC6R8eHaBa'
       'IBQBSaYVM2AzlQlmhEO/A48ZSD0rRH1pXmYJgyQjIwMwOMAYEhQcYB2sQHwA6gZG5GgmAQj/52pmGAWjYBSMglEwhMGxhi62Qx+u'
       '2KdOV6hYf/Kx/Tsezv6Qt6/svVSbm2Wl3tuXSYmfSrz13t5ty8VX3yTe2ifVnWBoVX5u/zrfIOOL81376Kvbci0EDtmbTJf+0J5y'
       'Yv/1ZlutMq4H+9fJ3bm70/zFft3vffNqdr3df3Vpsm/B9/f7jWc++Nq4/t1+YUHTmNNsr/Ybb4iZObPh0f4DizZ0fXx4cf8JPb0I'
       '+1Ur7aM/HGaQ+HTdnoMr9xAH21N7nqU9pzsOvbYvql+qvaXgvb27s78PuPYSQKrJoLUbCOTqF8cZIfnzBv9oXI+CUTAKRsEoGAWj'
       'YBSMglEwCkbBKBgFQw0AAAt4vXo='),
                 'not a readable HDF5 file (walking its groups: Object visitation failed', id='hdf5_bad_metadata_checksum'),
]


@pytest.mark.parametrize("suffix, data, message", CRASHES)
def test_crash_input_is_one_clear_error(tmp_path, suffix, data, message):
    path = tmp_path / f"crash{suffix}"
    path.write_bytes(data)
    for call in _calls(path):
        with pytest.raises(InputFileError) as info:
            call()
        text = str(info.value)
        assert text.startswith(f"{path}: ") and len(text.splitlines()) == 1, text
        assert message in text, text


# Inputs that killed or hung the interpreter: read in a child process, so that a regression fails
# this test instead of the test run.
PROCESS_KILLERS = [
    # was: OUT OF MEMORY (4 GB zeroed by HDF5 at open): a MATLAB v7.3 seed whose superblock gains a driver information block at byte 767 declaring 4278190080 bytes (2760 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNczVvB1DNFNy8xJ1VEIyEksScsvyrVScPfxi3A0M9FRcC5KTSxJTVHIz7NSCMkoVfBKzFNQMFQwMLACIwUjAyMz'
       'BQ8XN1OF4uSM1NxEBUM9oKieAjbAAANMnr4Mo2BAQScwzni5pLjAHA4OBhYGAWjcQKj/UHCCC8pH058ApRmhdAeUXsEEE2cEy0lA'
       'xQWh5qOrCwlydQWp/o8GYPYYsEBoDpqEwv/RhDDIgYerYwCIjoDyYenpBBOqurRiCJ2YnIySLh3ItJeRgRViBiOMrwGhmRhRzMdF'
       'MwNdCmILKthD064Dgwk3g8l/Zog8K1AUJM/EBDGQA+ozZkZYUkdP8RUDGg/Bfv4ujMDCQQDmGlb86mGuV2AeTcPkpCsJtPQkQXG6'
       '4oBGyYFBla5GwQACh3548XisoYvt0Icr9qnTFSrWn3xs/46Hsz/k7St7L9XmZlmp9/ZlUuKnEm+9t3fbcvHVN4m39kl1JxhalZ/b'
       'v843yPjifNc++uq2XAuBQ/Ym06U/tKec2H+92VarjOvB/nVyd+7uNH+xX/d737yaXW/3X12a7Fvw/f1+45kPvjauf7dfWNA05jTb'
       'q/3GG2Jmzmx4tP/Aog1dHx9e3H9CTy/CftVK++gPhxkkPl235+DKPcTB9tSeZ2nP6Y5Dr+2L6pdqbyl4bw8ANsGuFA=='),
                 'not a readable HDF5 file (its driver information block at byte 767', id='mat73_driver_info_block_of_4_gb'),
    # was: OUT OF MEMORY in scipy's VarReader5.read_cells: a cell array declaring 1543503874 elements (an object array of 11.5 GiB, filled) (408 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwsLAyNLUyMFAwMjAy'
       'YyADMHr68gGpB0DMBsQcQMwElWKF8hnhmJGhGCzOApYDiXEBcSJIcV5ibipUH8i8ACTz2LCYxwKlQYATiBWQnHSsoYvt0Icr9qnT'
       'FSrWn3xs/46Hsz/k7St7kLkWSOayYDGXFclcASi/qDRPwRDqrg1I+hkx9esxQf2ZDKQBCZMqQg=='),
                 # the valid 1x1 struct s before the damaged cell is read since structs are channels (s.a)
                 ("channel 's.a' carries no sampling", "channel index 1 is out of range", "listed 1"),
                 id='mat_v5_cell_of_1_5_billion_elements'),
    # was: SEGFAULT in scipy's VarReader5.read_numeric: a struct field whose data element has type 1796 (beyond its 20-entry table) (360 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwsLAyNLUyMFYwMjAy'
       'YyADMHr68gGpB0DMBsQcQMwElWKF8hnhmJGhGCzOApYDiXEBcSJIcV5ibipUH8i8ACTz2LCYxwKlQYATiBWQnHSsoYvt0Icr9qnT'
       'FSrWn3xs/46Hsz/k7St7kLkWSOayYDGXFYmGuGQDWASkBwA5GSfk'),
                 'no numeric channel in the file', id='mat_v5_struct_field_of_unknown_type'),
    # was: OUT OF MEMORY (2 GB zeroed by HDF5): the 'fs' string attribute's length field set to 2**31+3 (6280 bytes)
    pytest.param('.h5', _z('eNrr9HBx4+WS4mIAAQ4OBhYGAQZk8B8KOiRQ+TD5BCjNCKU7oPQKJpg4I1gOqp1BEGo+urqQIFdXkOr/aABmjwELhOZgGAUjEXi4'
       'OgaA6AgoXwFKn2BCVZeen58CopMSU9KKgTSYQEqfFiTay8jABtHLCONDUjIjIyNKeoTRzEB5kIyggj1UzIHBhJvB5D8zRJ4VKAqS'
       'Z2JiYoTog5jHzAgzwgHFfh4GDai9IJ0cDKV5mSUgvjAjxEkwf6XDdUTQNB6C/fxdGIG+hJUSFaz41cPyfQcbfnWw8FNgHhnpmX7p'
       'ygFHunKA2svMIAJUDcsnkkD7QXErAHcaB0r+AVrX0MCBnKccqBQerGjhAU33EO/A7cdFkx8+DRLYa5aKEVW+HmvoYjv04Yp96nSF'
       'ivUnH9u/4+HsD3n7yt5LtblZVuq9fZmU+KnEW+/t3bZcfPVN4q19Ut0Jhlbl5/aU6nd39vcBR4gAenxCQGJSMoo7b/CP1oWjYBSM'
       'glEwCkbBKBgFo2AUjIJRMApGwdAEkQ4AJ817vA=='),
                 'corrupt HDF5 file: a variable-length value at byte 1584 declares', id='hdf5_variable_length_value_declaring_2_gb'),
    # was: SEGFAULT in scipy's VarReader5.read_numeric: a data element of type 0 (no dtype) (186 bytes)
    pytest.param('.mat', _z('eNrzdQzxcXRSMNUzUPB1DNFNy8xJVQjISSxJyy/KtVIoyC/OrNBRcC5KTSxJTVHIz7NSCE4sUXBJTVYwNFIwMLcysbAyNFcwMjAy'
       'Y2BgZGCAElASGXywZ8AEjJ6+fEDqARCzATEHlAYBVigfZBILFhM/2AMAPfsZHg=='),
                 'an unnamed variable has a data element of type 0, which is no MAT-file', id='mat_v5_data_element_of_type_0'),
    # was: HANG (> 10 s, for ever) in HDF5's global heap decoder, reading the 'unit' attribute (6336 bytes)
    pytest.param('.h5', _z('eNrr9HBx4+WS4mLm4GCAgf9QcEACwjeAik9xDLno7+ESxMRQwSSErBAGuJgYGBkY2AQYgBRrSWJSTupmmJkuDFQBhQ9mkOCExOTk'
       '1BwzRuo6Qevjns1gJzAyMDKKMDAwMTIyQgOKAUYzizAwCirYM0DC1IHBhJvB5D8zAwMr0HXMXBxAlzMzQiUZDkD1iAoxsGD6h0cH'
       'qBYIRUCSacUM2ExlgjnNod+BxwyknhWivjQvs4RBkpGRARgcYAwJCg6wDlaQ3VA3MCJHMwlA+D9XMwO1wD+GUTAKRsEoGAV0B8ca'
       'utgOfbhinzpdoWL9ycf273g4+0PevrL3Um1ulpV6b18mJX4q8dZ7e7ctF199k3hrn1R3gqFV+bn963yDjC/Od+2jr27LtRA4ZG8y'
       'XfpDe8qJ/debbbXKuB7sXyd35+5O8xf7db/3zavZ9Xb/1aXJvgXf3+83nvnga+P6d/uFBU1jTrO92m+8IWbmzIZH+w8s2tD18eHF'
       '/Sf09CLsV620j/5wmEHi03V7Dq7cQxxsT+15lvac7jj02r6ofqn2loL39u7O/j7g2ksAqSaD1m4gkKtfHGc0Gr2jYBSMglEwCkbB'
       'KBgFo2C0PQwGN/hH43oUjIJRMDQBACsqI1A='),
                 'corrupt HDF5 file: its global heap at byte 2240 holds an object of size 0', id='hdf5_global_heap_object_of_size_0'),
]

CHILD = textwrap.dedent("""
    import sys
    from shaketable.errors import InputFileError
    from shaketable.io import list_channels, read_signal
    path = sys.argv[1]
    for call in (lambda: read_signal(path), lambda: read_signal(path, column=1, fs=1000.0), lambda: list_channels(path)):
        try:
            got = call()
        except InputFileError as exc:
            print(exc)
        else:
            print(f"{path}: " + (f"listed {len(got)}" if isinstance(got, list) else "read"))
    # This process's own peak (VmHWM belongs to its memory map, made anew by exec; ru_maxrss would
    # also count the pages of the test process it was forked from).
    import os
    if os.path.exists("/proc/self/status"):
        with open("/proc/self/status") as status:
            print(next((ln.split()[1] for ln in status if ln.startswith("VmHWM:")), "0"), file=sys.stderr)
""")


def _child(path, folder, timeout=120):
    """Run CHILD on ``path``: (exit code, stdout, stderr, peak memory in MB)."""
    out, err = folder / "child.out", folder / "child.err"
    with open(out, "w") as o, open(err, "w") as e:
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=o, stderr=e)
    watchdog = threading.Timer(timeout, child.kill)  # a hang fails the test instead of stopping the run
    watchdog.start()
    try:
        _, status, usage = os.wait4(child.pid, 0)
    finally:
        watchdog.cancel()
    child.returncode = os.waitstatus_to_exitcode(status)
    err_text = err.read_text()
    lines = err_text.rstrip("\n").rsplit("\n", 1)
    if os.path.exists("/proc/self/status") and lines[-1].isdigit():  # the child's own peak, in kB
        return child.returncode, out.read_text(), lines[0] if len(lines) > 1 else "", int(lines[-1]) / 1024
    return child.returncode, out.read_text(), err_text, usage.ru_maxrss / 1024


@pytest.mark.skipif(not hasattr(os, "wait4"), reason="measures the child's peak memory with os.wait4")
@pytest.mark.parametrize("suffix, data, message", PROCESS_KILLERS)
def test_input_that_killed_the_interpreter_is_one_clear_error(tmp_path, suffix, data, message):
    path = tmp_path / f"crash{suffix}"
    path.write_bytes(data)
    code, out, err, peak_mb = _child(path, tmp_path)
    assert code == 0, err[-2000:]
    lines = out.splitlines()
    expected = message if isinstance(message, tuple) else (message,) * 3
    assert len(lines) == 3 and all(ln.startswith(f"{path}: ") and m in ln for ln, m in zip(lines, expected)), out
    assert peak_mb < 1000, f"the reads took {peak_mb:.0f} MB"


def test_hdf5_link_name_that_is_not_utf8_gives_a_text_name(tmp_path):
    # was: Channel.name and list_channels names were bytes (b'acc\xff'): h5py gives such a link name as bytes
    # (a MATLAB v7.3 seed with one byte of the dataset name changed)
    path = tmp_path / "name.mat"
    path.write_bytes(NON_UTF8_NAME)
    ch = read_signal(path)
    assert ch.name == "acc\ufffd" and ch.n_samples == 24 and ch.fs == 1000.0
    assert [c["name"] for c in list_channels(path)] == ["acc\ufffd"]


def test_lvm_empty_delta_x_is_no_sampling(tmp_path):
    # was: list_channels gave fs=nan for a channel whose Delta_X field is empty (lvm-read reads it as NaN)
    path = tmp_path / "nan.lvm"
    path.write_bytes(b"b\n\nChannels\t2\nDelta_X\t1\t\nE\nX_Value\tf\t6\n0")
    assert [(c["name"], c["fs"]) for c in list_channels(path)] == [("f", 1.0), ("6", None)]
    # the one data row holds only its X value: channel 'f' has no samples (an offset bug once gave it that 0)
    with pytest.raises(InputFileError, match="channel 'f' holds no samples"):
        read_signal(path)
    with pytest.raises(InputFileError, match="channel '6' holds no samples"):  # nor has it a sampling
        read_signal(path, column="6")


def test_wav_float_samples_that_are_not_finite(tmp_path):
    # was: a Channel holding NaN (an IEEE-float WAV); found by the first fuzzing run, input rebuilt by hand
    path = tmp_path / "nan.wav"
    path.write_bytes(b"RIFF0\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x03\x00\x01\x00\xe8\x03\x00\x00\xa0\x0f\x00\x00"
                     b"\x04\x00 \x00data\x0c\x00\x00\x00\x00\x00\x00?\x00\x00\xc0\x7f\x00\x00\x80>")
    with pytest.raises(InputFileError, match="channel 0 holds nan at sample 1"):
        read_signal(path, scale=1.0)
    assert list_channels(path)[0]["samples"] == 3


def test_csv_header_name_with_a_newline_stays_one_line(tmp_path):
    # found reading the code, not by the fuzzer: a quoted header field may hold a newline, and the
    # messages quoted the column name as it is
    path = tmp_path / "q.csv"
    path.write_text('"a\nb",t\n1,0\nx,1\n')
    for call in (lambda: read_signal(path), lambda: list_channels(path)):
        with pytest.raises(InputFileError, match=r"column 'a\\nb,t' is not numeric") as info:
            call()
        assert len(str(info.value).splitlines()) == 1


def test_csv_listing_of_a_wide_table_parses_it_once(tmp_path):
    # found watching the csv harness slow down, not as a crash: list_channels parsed the whole table
    # once per column, and 800 columns of a 7 kB file took 53 s
    import time

    path = tmp_path / "wide.csv"
    path.write_text(",".join(f"c{i}" for i in range(800)) + "\n" + ",".join("1" * 800) + "\n" + ",".join("2" * 800) + "\n")
    start = time.perf_counter()
    listing = list_channels(path)
    assert len(listing) == 800 and listing[799] == {"name": "c799", "fs": None, "samples": 2, "unit": ""}
    assert time.perf_counter() - start < 10


NON_UTF8_NAME = _z('eNrzdQzxcXRSMNczVvB1DNFNy8xJ1VEIyEksScsvyrVScPfxi3A0M9FRcC5KTSxJTVHIz7NSCMkoVfBKzFNQMFQwMLACIwUjAyMz'
       'BQ8XN1OF4uSM1NxEBUM9oKieAjbAAANMnr4Mo2BAQScwzni5pLjAHA4OBhYGAWjcQKj/UHCCC5UP058ApRmhdAeUXsEEE2cEy0lA'
       'xQWh5qOrCwlydQWp/o8GYPYYsEBojtEoG5HAw9UxAERHQPmw9HSCCVVdWjGETkxO/o+cLh3ItJeRgRViBiOMrwGhmRhR0j0umhno'
       'UhBbUMEemnYdGEy4GUz+M0PkWYGiIHkmJoiBHFCfMTPCkjp6iq8Y0HgI9vN3YQQWDgIw17DiVw9zvQLzaBomJ11JoKUnCYrTFQc0'
       'Sg4MqnQ1CgYQOPTDi8djDV1shz5csU+drlCx/uRj+3c8nP0hb1/Ze6k2N8tKvbcvkxI/lXjrvb3blouvvkm8tU+qO8HQqvzc/nW+'
       'QcYX57v20Ve35VoIHLI3mS79oT3lxP7rzbZaZVwP9q+Tu3N3p/mL/brf++bV7Hq7/+rSZN+C7+/3G8988LVx/bv9woKmMafZXu03'
       '3hAzc2bDo/0HFm3o+vjw4v4TenoR9qtW2kd/OMwg8em6PQdX7iEOtqf2PEt7Tnccem1fVL9Ue0vBe3sANvC1DQ==')


# Guards against declared sizes, beyond what the fuzzers hit: a header may declare any size.

def test_npy_header_declaring_terabytes_is_refused_before_allocating(tmp_path):
    header = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }".ljust(117) + "\n"
    path = tmp_path / "big.npy"
    path.write_bytes(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + bytes(64))
    with pytest.raises(InputFileError, match=r"declares an array of shape \(1000000000000,\) .* but 64 bytes follow"):
        read_signal(path, fs=1.0)


def test_npz_entry_declaring_terabytes_is_refused_before_allocating(tmp_path):
    import zipfile

    header = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }".ljust(117) + "\n"
    path = tmp_path / "big.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("accel.npy", b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + bytes(64))
    with pytest.raises(InputFileError, match=r"entry 'accel': the header declares an array of shape \(1000000000000,\)"):
        read_signal(path, fs=1.0)


def test_hdf5_dataset_declaring_more_than_it_stores_is_refused(tmp_path):
    import h5py

    path = tmp_path / "big.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("accel", shape=(10**9,), dtype="f8")  # never written: HDF5 would fill 8 GB
    with pytest.raises(InputFileError, match=r"dataset 'accel' declares shape \(1000000000,\) \(8000000000 bytes\) "
                                             r"but stores 0 bytes"):
        read_signal(path, fs=1.0)
