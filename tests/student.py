"""A browser-less student: a websocket client speaking viser's protocol, for load, leak and hostile-input tests.

Connecting opens a tab (the server makes a Session for it); `send_value` sends the GuiUpdateMessage
that a widget would send, or one crafted by hand (NaN, an option the dropdown never offered). The
server's replies are read and dropped, so that its send buffers never fill.
"""

import asyncio
import threading

import msgspec
import viser
import websockets


class Student:
    def __init__(self, url: str):
        self.url = url.replace("http://", "ws://")
        self.loop = asyncio.new_event_loop()
        self.ready = threading.Event()
        self.closed = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()
        if not self.ready.wait(30):
            raise TimeoutError(f"could not connect to {self.url}")

    def _run(self) -> None:
        asyncio.set_event_loop(self.loop)
        self.loop.run_until_complete(self._main())

    async def _main(self) -> None:
        async with websockets.connect(self.url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                                      close_timeout=2) as ws:
            self.ws = ws
            # viser counts a client as connected once it reports its camera, as the page does on load
            await ws.send(msgspec.msgpack.encode({
                "type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, -3.0, 2.0],
                "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 900, "image_width": 1400,
                "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0]}))
            self.ready.set()
            try:
                async for _ in ws:  # drain whatever the server sends
                    pass
            except websockets.ConnectionClosed as err:
                self.close_reason = err
        self.closed.set()

    def send_value(self, handle, value) -> None:
        """What the page sends when the widget `handle` (a server-side viser handle) changes to `value`."""
        payload = msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": handle._impl.uuid,
                                          "updates": {"value": value}})
        asyncio.run_coroutine_threadsafe(self.ws.send(payload), self.loop).result(10)

    close_reason = None

    def close(self) -> None:
        """Drop the connection, as a closed tab does (the graceful close handshake can stall on a busy stream)."""
        if not self.closed.is_set() and self.loop.is_running():
            self.loop.call_soon_threadsafe(self.ws.transport.abort)
        self.thread.join(10)
