"""The rules of each kind of task, one module each (registered in ``adrl.worlds.tasks``)."""
