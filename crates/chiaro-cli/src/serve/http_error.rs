//! A refused request: its HTTP status and the message the page shows.

#[derive(Debug, Clone, PartialEq)]
pub struct HttpError {
    pub status: u16,
    pub message: String,
}

impl HttpError {
    pub fn new(status: u16, message: impl Into<String>) -> HttpError {
        HttpError { status, message: message.into() }
    }
    pub fn bad_request(message: impl Into<String>) -> HttpError {
        HttpError::new(400, message)
    }
    pub fn forbidden(message: impl Into<String>) -> HttpError {
        HttpError::new(403, message)
    }
    pub fn not_found(message: impl Into<String>) -> HttpError {
        HttpError::new(404, message)
    }
}

impl std::fmt::Display for HttpError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{} {}", self.status, self.message)
    }
}
