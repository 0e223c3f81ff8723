"""The one exception type of the point-cloud readers."""


class PointCloudFormatError(ValueError):
    """A point-cloud file cannot be read as points.

    Raised for a missing file, an unknown extension, an unreadable or corrupt file, a wrong
    array shape or a file without points.  The message is one line meant for a user and names
    the file.
    """
