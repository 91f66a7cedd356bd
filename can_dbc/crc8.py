"""The CRC-8 functions the protection schemes use, from crcmod (crcmod-plus: a C implementation).

crcmod's ``initCrc`` is the register's initial value XORed with the final XOR (its documented convention),
so CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF) is ``initCrc=0x00``. Check values over b"123456789":
SAE J1850 0x4B, AUTOSAR (poly 0x2F, init 0xFF, xor-out 0xFF) 0xDF (tests/can/test_protection.py).
"""

from __future__ import annotations

import crcmod

crc8_sae_j1850 = crcmod.mkCrcFun(0x11D, initCrc=0x00, rev=False, xorOut=0xFF)
crc8_autosar = crcmod.mkCrcFun(0x12F, initCrc=0x00, rev=False, xorOut=0xFF)
# opendbc's comma body: poly 0xD5, init 0xFF, no final XOR, over the payload from its second-last byte down
crc8_poly_d5 = crcmod.mkCrcFun(0x1D5, initCrc=0xFF, rev=False, xorOut=0x00)
