"""Motion synthesis and style transfer cases (paper, "Motion Synthesis", "Style Transfer").

* **HumanAct12**: the 12 action categories, the prompt is the category name as in HumanAct12
  ("Warm up", "Lift_dumbbell" …; supplementary "User Study").
* **Olympic sports**: the paper's 22 sports (MotionCLIP's list without the ones that cannot be
  tracked on the ground), as sentences starting with "A person".
* **Style transfer**: Jump, Walk and Stand, each in the 8 styles, "A person walks happily" …

The paper evaluates these by a user study only (side-by-side videos, see :mod:`.compare`); the
tables here add what can be measured: keyframes, duration, tracking and plausibility.
"""

from __future__ import annotations

from freemotion.tasks.cases import Case, slug

#: HumanAct12's action categories (the paper's table order, its spelling).
HUMANACT12 = ("Warm up", "Walk", "Run", "Jump", "Drink", "Lift_dumbbell", "Sit", "Eat",
              "Turn_steering_wheel", "Phone", "Boxing", "Throw")

#: The paper's 22 Olympic sports (supplementary "Mapping of Olympic Sports", in its order) and
#: their prompts.
OLYMPIC_SPORTS: dict[str, str] = {
    "Skateboarding": "A person is skateboarding",
    "Lay up": "A person does a lay up in basketball",
    "Javelin throw": "A person throws a javelin",
    "Jump shot": "A person takes a jump shot in basketball",
    "Badminton": "A person plays badminton",
    "Volley": "A person plays a volley in volleyball",
    "Frisbee": "A person throws a frisbee",
    "Handball": "A person throws a handball",
    "Table tennis": "A person plays table tennis",
    "Serve tennis": "A person serves in tennis",
    "Wrestle": "A person wrestles",
    "Rugby sevens": "A person plays rugby sevens",
    "Fencing": "A person is fencing",
    "Discus throw": "A person throws a discus",
    "Gymnastics": "A person does gymnastics",
    "Taekwondo": "A person does taekwondo",
    "Tennis": "A person plays tennis",
    "Boxing": "A person is boxing",
    "Football": "A person plays football",
    "High jump": "A person does a high jump",
    "Ballet": "A person dances ballet",
    "Long jump": "A person does a long jump",
}

#: Style transfer: the actions and the paper's 8 styles with the adverbial phrase of each.
STYLE_ACTIONS: dict[str, str] = {"Jump": "jumps", "Walk": "walks", "Stand": "stands"}
STYLE_PHRASES: dict[str, str] = {
    "happy": "happily", "proud": "proudly", "angry": "angrily", "childlike": "like a child",
    "depressed": "in a depressed way", "drunk": "like a drunk person",
    "old": "like an old person", "heavy": "heavily, like a heavy person",
}


def synthesis_cases() -> list[Case]:
    """The 12 HumanAct12 cases, then the 22 Olympic sports."""
    out = [Case(slug(a), a, "humanact12", a.replace("_", " ")) for a in HUMANACT12]
    out += [Case(f"olympic_{slug(s)}", p, "olympic", s) for s, p in OLYMPIC_SPORTS.items()]
    return out


def style_cases() -> list[Case]:
    """Jump, Walk, Stand × the 8 styles (24 cases), named ``walk_happy`` …"""
    return [Case(f"{slug(a)}_{s}", f"A person {verb} {STYLE_PHRASES[s]}", a, s)
            for a, verb in STYLE_ACTIONS.items() for s in STYLE_PHRASES]
