"""A pybullet world of its own: a DIRECT client (no screen, no GPU) that closes with `with`."""

import pybullet as p


class DirectClient:
    """Owns one pybullet DIRECT connection, `self.client`; several can exist at once."""

    def __init__(self):
        self.client = p.connect(p.DIRECT)

    def close(self):
        if self.client is not None and self.client >= 0:
            p.disconnect(physicsClientId=self.client)
        self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.close()
