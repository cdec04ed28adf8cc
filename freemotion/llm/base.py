"""The one interface every chat-model backend implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

from .types import Completion, GenerationParams, Message

__all__ = ["ChatModel"]


class ChatModel(ABC):
    """A chat model: a conversation (text and PNG images) in, one text answer out.

    Subclasses set :attr:`name` to the spec string that recreates them through
    :func:`freemotion.llm.create_model` (e.g. ``"openai:gpt-4o"``). The name is part of the
    request fingerprint (see :func:`freemotion.llm.fingerprint`), so wrappers such as
    :class:`~freemotion.llm.cache.CachedModel` keep the name of the model they wrap.

    Implementations raise only :class:`~freemotion.llm.errors.LLMError` subclasses.
    """

    name: str

    @abstractmethod
    def complete(self, messages: Sequence[Message], params: GenerationParams) -> Completion:
        """Answer the conversation *messages* (oldest first) sampled with *params*."""

    def close(self) -> None:  # noqa: B027 - optional hook, not abstract
        """Release network clients or files. The default does nothing."""

    def __enter__(self) -> ChatModel:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({getattr(self, 'name', '?')!r})"
