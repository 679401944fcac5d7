"""Messages from a page, checked where viser receives them, before any handle changes.

What viser 1.1.1 does with a crafted message, and what the lab does instead:
- a GuiUpdateMessage may name any attribute of a handle's state (`props`, `update_cb`, `removed`…) and viser
  sets it; a value its type cannot take (a list for a slider, a 1 MB string) raises inside an asyncio task, whose
  unretrieved exception logs a whole traceback with the value in it. The lab passes on only `{"value": …}`
  updates whose value casts to the control's type; others are refused, told to the tab, logged in one line.
- a file transfer aimed at any input's id (a slider's too) is buffered, without a cap, until it completes or the
  tab closes. No control of the lab takes a file: every upload message is dropped unread.
- any other exception of a message's handling is logged in one line (lab/ui/log.py), never as a traceback.
"""

from collections.abc import Callable

from viser import _messages

from lab.common.text import cut
from lab.ui.log import refusals


def closed(client) -> bool:
    """The tab's connection has ended. viser may register a tab (and run its connect callback) after its
    connection closed and its disconnect ran: such a tab gets no disconnect callback ever."""
    buffer = getattr(getattr(client._websock_connection, "_state", None), "message_buffer", None)
    return bool(getattr(buffer, "done", False))


def guard_messages(gui, told: Callable[[str], None] | None = None) -> None:
    """Put the lab's checks in front of viser's handlers of one GUI (the server's, or one tab's): `told(text)`
    shows a refusal to the tab."""
    interface = gui._websock_interface
    _replace(interface, _messages.GuiUpdateMessage, gui._handle_gui_updates, _checked_update(gui, told))
    for message, handler in ((_messages.FileTransferStartUpload, gui._handle_file_transfer_start),
                             (_messages.FileTransferPart, gui._handle_file_transfer_part)):
        _replace(interface, message, handler, _dropped_upload(told))


def _replace(interface, message, handler, checked) -> None:
    try:
        interface.unregister_handler(message, handler)
    except (AssertionError, ValueError):  # already replaced
        return
    interface.register_handler(message, checked)


def _cast(current, value):
    """The value as viser would store it (its cast), or TypeError/ValueError."""
    if isinstance(current, tuple):
        if not isinstance(value, (list, tuple)) or len(value) > 64:
            raise TypeError("must be a list")
        return tuple(type(current[0])(v) for v in value) if current else tuple(value)
    if isinstance(current, (bool, str)) and not isinstance(value, type(current)):
        raise TypeError(f"must be a {type(current).__name__}")
    if not isinstance(current, bool) and isinstance(current, (int, float)) and (
            isinstance(value, bool) or not isinstance(value, (int, float))):
        raise TypeError("must be a number")
    return type(current)(value)


def _checked_update(gui, told):
    async def checked(client_id, message) -> None:
        handle = gui._gui_input_handle_from_uuid.get(message.uuid)
        if handle is None or handle._impl.removed:
            return
        name = getattr(handle, "label", None) or "a control"
        if set(message.updates) != {"value"}:
            reason = f"only a control's value can be sent (got the field(s) {cut(sorted(message.updates))})"
            _refuse(client_id, name, reason, None, told)
            return
        value = message.updates["value"]
        try:
            _cast(handle._impl.value, value)
        except (TypeError, ValueError, OverflowError, RecursionError) as err:
            _refuse(client_id, name, f"not a value this control takes ({cut(err, 80)})", value, told)
            return
        try:
            await gui._handle_gui_updates(client_id, message)
        except Exception as err:  # viser's own handling failed: one line, the server goes on
            refusals.note(f"tab {client_id}", name, f"{type(err).__name__}: {cut(err, 120)}")
    return checked


def _dropped_upload(told):
    def dropped(client_id, message) -> None:
        _refuse(client_id, "upload", "no control of the lab takes a file; the transfer is dropped unread", None,
                told if isinstance(message, _messages.FileTransferStartUpload) else None)
    return dropped


def _refuse(client_id, name: str, reason: str, value, told) -> None:
    refusals.note(f"tab {client_id}", name, reason, value)
    if told is not None:
        shown = "" if value is None else f" (got {cut(value)})"
        try:
            told(f"{name}: {reason}{shown}")
        except Exception:
            pass


def quiet_loop_errors(loop) -> None:
    """An exception no task retrieved (viser's handlers run as tasks): one line in the log, not a traceback."""
    def handler(loop, context) -> None:
        err = context.get("exception")
        refusals.note("server", "message handling", f"{type(err).__name__}: {cut(err, 120)}" if err is not None
                      else cut(context.get("message", "an error"), 120))
    loop.call_soon_threadsafe(loop.set_exception_handler, handler)
